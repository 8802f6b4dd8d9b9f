#include "platform/linux/geomagnetic_files.hpp"

#include <GeographicLib/MagneticModel.hpp>
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace strapdown {
namespace {
std::string executable_folder() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}
}  // namespace

std::vector<std::string> geomagnetic_model_folders(const GeomagneticConfig& config) {
  if (!config.model_path.empty()) return {config.model_path};
  std::vector<std::string> folders;
  auto add = [&](const std::string& folder) {
    if (!folder.empty() && std::find(folders.begin(), folders.end(), folder) == folders.end()) folders.push_back(folder);
  };
  const std::string exe_dir = executable_folder();
  if (!exe_dir.empty()) {
    add((std::filesystem::path(exe_dir) / ".." / "magnetic").lexically_normal().string());
    add((std::filesystem::path(exe_dir) / ".." / "share" / "strapdown" / "magnetic").lexically_normal().string());
  }
  if (const char* env = std::getenv("GEOGRAPHICLIB_MAGNETIC_PATH"); env != nullptr) add(env);
  add(GeographicLib::MagneticModel::DefaultMagneticPath());
  add("/usr/share/GeographicLib/magnetic");
  return folders;
}

GeomagneticModel::LoadResult load_geomagnetic_model(const GeomagneticConfig& config) {
  return GeomagneticModel::load(config.model_name, geomagnetic_model_folders(config));
}

double decimal_year_now() {
  using namespace std::chrono;
  const auto now = system_clock::now();
  const sys_days today = floor<days>(now);
  const year_month_day ymd{today};
  const sys_days start = sys_days{ymd.year() / January / 1};
  const sys_days next = sys_days{(ymd.year() + years{1}) / January / 1};
  const double elapsed_days = duration<double, days::period>(now - start).count();
  const double year_days = static_cast<double>((next - start).count());
  return static_cast<double>(static_cast<int>(ymd.year())) + elapsed_days / year_days;
}

}  // namespace strapdown
