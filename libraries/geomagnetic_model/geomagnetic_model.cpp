#include "libraries/geomagnetic_model/geomagnetic_model.hpp"

#include <GeographicLib/MagneticModel.hpp>
#include <filesystem>
#include <system_error>

namespace strapdown {

std::atomic<long> GeomagneticModel::load_count_{0};

GeomagneticModel::~GeomagneticModel() = default;

GeomagneticModel::LoadResult GeomagneticModel::load(const std::string& name, const std::vector<std::string>& folders) {
  LoadResult result;
  std::string tried;
  for (const std::string& folder : folders) {
    if (folder.empty()) continue;
    const std::filesystem::path file = std::filesystem::path(folder) / (name + ".wmm");
    tried += (tried.empty() ? "" : ", ") + folder;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) continue;
    // The first folder holding NAME.wmm decides: a corrupt file there is an error, not a reason
    // to fall back silently to another copy of the model.
    try {
      auto model = std::unique_ptr<GeomagneticModel>(new GeomagneticModel());
      model->model_ = std::make_unique<GeographicLib::MagneticModel>(name, folder);
      const GeographicLib::MagneticModel& m = *model->model_;
      model->name_ = m.MagneticModelName();
      model->description_ = m.Description();
      model->file_ = m.MagneticFile();
      model->min_year_ = m.MinTime();
      model->max_year_ = m.MaxTime();
      model->min_height_m_ = m.MinHeight();
      model->max_height_m_ = m.MaxHeight();
      result.model = std::move(model);
      load_count_.fetch_add(1);
    } catch (const std::exception& e) {
      result.error = "geomagnetic model '" + name + "' in '" + file.string() + "' cannot be loaded: " + e.what();
    }
    return result;
  }
  result.error = "geomagnetic model '" + name + "' not found (no " + name + ".wmm in " +
                 (tried.empty() ? std::string("any folder") : tried) +
                 "); set geomagnetic.model_path or GEOGRAPHICLIB_MAGNETIC_PATH, or install it with "
                 "geographiclib-get-magnetic " + name;
  return result;
}

GeomagneticField GeomagneticModel::evaluate(double decimal_year, double lat_deg, double lon_deg, double alt_m) const {
  // GeographicLib's axes are east, north, up.
  double east_nT = 0, north_nT = 0, up_nT = 0;
  (*model_)(decimal_year, lat_deg, lon_deg, alt_m, east_nT, north_nT, up_nT);
  GeomagneticField f;
  GeographicLib::MagneticModel::FieldComponents(east_nT, north_nT, up_nT, f.H_nT, f.F_nT, f.declination_deg,
                                                f.inclination_deg);
  f.X_nT = north_nT;
  f.Y_nT = east_nT;
  f.Z_nT = -up_nT;
  f.within_time_window = decimal_year >= min_year_ && decimal_year <= max_year_;
  f.within_height_window = alt_m >= min_height_m_ && alt_m <= max_height_m_;
  return f;
}

}  // namespace strapdown
