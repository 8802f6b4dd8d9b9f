// geomagnetic_model: the carried WMM2025, loaded through our own search, reproduces NOAA's test
// values; validity, load errors and the search path behave as the design note says.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "libraries/geomagnetic_model/geomagnetic_model.hpp"
#include "platform/linux/geomagnetic_files.hpp"
#include "tests/support/csv_table.hpp"

using namespace strapdown;
namespace fs = std::filesystem;

namespace {
const std::string kBuildModels = std::string(STRAPDOWN_BINARY_DIR) + "/magnetic";

std::unique_ptr<GeomagneticModel> wmm2025() {
  GeomagneticModel::LoadResult r = GeomagneticModel::load("wmm2025", {kBuildModels});
  EXPECT_TRUE(r.model) << r.error;
  return std::move(r.model);
}
}  // namespace

TEST(GeomagneticModel, ReproducesNoaasWmm2025TestValuesToTheirPrintedPrecision) {
  const auto model = wmm2025();
  ASSERT_TRUE(model);
  const auto rows = strapdown::testing::read_csv(std::string(STRAPDOWN_SOURCE_DIR) + "/tests/geomagnetic_model/wmm2025_test_values.csv");
  ASSERT_EQ(rows.size(), 12u);
  double max_angle = 0, max_nT = 0;
  for (const auto& r : rows) {
    const GeomagneticField f =
        model->evaluate(r.at("decimal_year"), r.at("lat_deg"), r.at("lon_deg"), r.at("height_km") * 1000.0);
    const std::string where = "at " + std::to_string(r.at("lat_deg")) + "," + std::to_string(r.at("lon_deg")) + " " +
                              std::to_string(r.at("decimal_year"));
    // NOAA prints degrees to 0.01 and nT to 0.1: half a printed digit plus the tolerance asked for.
    EXPECT_NEAR(f.declination_deg, r.at("D_deg"), 0.01) << where;
    EXPECT_NEAR(f.inclination_deg, r.at("I_deg"), 0.01) << where;
    EXPECT_NEAR(f.X_nT, r.at("X_nT"), 1.0) << where;
    EXPECT_NEAR(f.Y_nT, r.at("Y_nT"), 1.0) << where;
    EXPECT_NEAR(f.Z_nT, r.at("Z_nT"), 1.0) << where;
    EXPECT_NEAR(f.H_nT, r.at("H_nT"), 1.0) << where;
    EXPECT_NEAR(f.F_nT, r.at("F_nT"), 1.0) << where;
    EXPECT_TRUE(f.within_time_window);
    max_angle = std::max({max_angle, std::abs(f.declination_deg - r.at("D_deg")), std::abs(f.inclination_deg - r.at("I_deg"))});
    for (const char* c : {"X_nT", "Y_nT", "Z_nT", "H_nT", "F_nT"}) {
      const double ours = std::string(c) == "X_nT"   ? f.X_nT
                          : std::string(c) == "Y_nT" ? f.Y_nT
                          : std::string(c) == "Z_nT" ? f.Z_nT
                          : std::string(c) == "H_nT" ? f.H_nT
                                                     : f.F_nT;
      max_nT = std::max(max_nT, std::abs(ours - r.at(c)));
    }
  }
  std::printf("NOAA WMM2025 test values: max |dD|,|dI| %.4f deg, max component difference %.3f nT\n", max_angle, max_nT);
}

TEST(GeomagneticModel, StatesItsNameAndValidityWindow) {
  const auto model = wmm2025();
  ASSERT_TRUE(model);
  EXPECT_EQ(model->name(), "wmm2025");
  EXPECT_EQ(model->min_year(), 2025.0);
  EXPECT_EQ(model->max_year(), 2030.0);
  EXPECT_NE(model->description().find("2025"), std::string::npos);
}

TEST(GeomagneticModel, OutsideTheValidityWindowStillComputesAndSaysSo) {
  const auto model = wmm2025();
  ASSERT_TRUE(model);
  for (double year : {2024.99, 2030.01, 2033.0}) {
    const GeomagneticField f = model->evaluate(year, 45.0, 10.0, 0.0);
    EXPECT_FALSE(f.within_time_window) << year;
    EXPECT_TRUE(std::isfinite(f.declination_deg) && f.F_nT > 20000 && f.F_nT < 70000) << year;
  }
  EXPECT_TRUE(model->evaluate(2025.0, 45.0, 10.0, 0.0).within_time_window);
  EXPECT_TRUE(model->evaluate(2030.0, 45.0, 10.0, 0.0).within_time_window);
}

TEST(GeomagneticModel, MissingModelIsAnErrorNamingTheModelAndEveryFolderTried) {
  const long before = GeomagneticModel::load_count();
  GeomagneticModel::LoadResult r = GeomagneticModel::load("igrf99", {"/nonexistent/a", kBuildModels});
  EXPECT_FALSE(r.model);
  EXPECT_NE(r.error.find("'igrf99' not found"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("/nonexistent/a"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find(kBuildModels), std::string::npos) << r.error;
  EXPECT_EQ(GeomagneticModel::load_count(), before);
}

TEST(GeomagneticModel, CorruptModelFileIsAnErrorNotAFallBackToAnotherCopy) {
  strapdown::testing::TempDir dir;
  const std::string folder = dir.file("");
  std::ofstream(dir.file("wmm2025.wmm")) << "WMMF-2\nName wmm2025\nID WMM2025A\n";  // no .cof next to it
  GeomagneticModel::LoadResult r = GeomagneticModel::load("wmm2025", {folder, kBuildModels});
  EXPECT_FALSE(r.model);
  EXPECT_NE(r.error.find("cannot be loaded"), std::string::npos) << r.error;
}

TEST(GeomagneticModel, AnotherModelIsFoundByNameInItsFolder) {
  // Stand-in for a user-installed model (igrf13, wmmhr): the same files under another name.
  strapdown::testing::TempDir dir;
  fs::copy_file(kBuildModels + "/wmm2025.wmm", dir.file("mymodel.wmm"));
  fs::copy_file(kBuildModels + "/wmm2025.wmm.cof", dir.file("mymodel.wmm.cof"));
  GeomagneticModel::LoadResult r = GeomagneticModel::load("mymodel", {kBuildModels, dir.file("")});
  ASSERT_TRUE(r.model) << r.error;
  EXPECT_NE(r.model->file().find("mymodel.wmm"), std::string::npos);
}

TEST(GeomagneticModel, EachSuccessfulLoadIsCounted) {
  const long before = GeomagneticModel::load_count();
  auto a = wmm2025();
  EXPECT_EQ(GeomagneticModel::load_count(), before + 1);
}

TEST(GeomagneticFiles, DefaultSearchFindsTheBuildsModelFirstThenTheUsersThenTheSystemFolder) {
  ::setenv("GEOGRAPHICLIB_MAGNETIC_PATH", "/opt/user-models", 1);
  const std::vector<std::string> folders = geomagnetic_model_folders(GeomagneticConfig{});
  ::unsetenv("GEOGRAPHICLIB_MAGNETIC_PATH");
  ASSERT_GE(folders.size(), 3u);
  EXPECT_EQ(fs::weakly_canonical(folders[0]), fs::weakly_canonical(kBuildModels));  // test binaries live in bin/
  const auto user = std::find(folders.begin(), folders.end(), "/opt/user-models");
  const auto system = std::find(folders.begin(), folders.end(), "/usr/share/GeographicLib/magnetic");
  ASSERT_NE(user, folders.end());
  ASSERT_NE(system, folders.end());
  EXPECT_LT(user, system);
}

TEST(GeomagneticFiles, AConfiguredModelPathIsTheOnlyFolderSearched) {
  GeomagneticConfig config;
  config.model_path = "/somewhere/else";
  EXPECT_EQ(geomagnetic_model_folders(config), std::vector<std::string>{"/somewhere/else"});
  config.model_name = "wmm2025";
  EXPECT_FALSE(load_geomagnetic_model(config).model);
}

TEST(GeomagneticFiles, GeographiclibMagneticPathFindsAUserInstalledModel) {
  strapdown::testing::TempDir dir;
  fs::copy_file(kBuildModels + "/wmm2025.wmm", dir.file("usermodel.wmm"));
  fs::copy_file(kBuildModels + "/wmm2025.wmm.cof", dir.file("usermodel.wmm.cof"));
  GeomagneticConfig config;
  config.model_name = "usermodel";
  EXPECT_FALSE(load_geomagnetic_model(config).model);
  ::setenv("GEOGRAPHICLIB_MAGNETIC_PATH", dir.file("").c_str(), 1);
  GeomagneticModel::LoadResult r = load_geomagnetic_model(config);
  ::unsetenv("GEOGRAPHICLIB_MAGNETIC_PATH");
  EXPECT_TRUE(r.model) << r.error;
}

TEST(GeomagneticFiles, TodayIsADecimalYearWithinTheCalendarYear) {
  const double year = decimal_year_now();
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  EXPECT_GE(year, 1900.0 + utc.tm_year);
  EXPECT_LT(year, 1901.0 + utc.tm_year);
  EXPECT_NEAR(year - (1900 + utc.tm_year), utc.tm_yday / 365.0, 2.0 / 365.0);
}
