// geomagnetic_model: a spherical-harmonic model of the Earth's main field (WMM2025 by default)
// evaluated with GeographicLib::MagneticModel. Built once at start-up: loading reads files and
// allocates; evaluation allocates nothing (tests/operational_loop_allocation proves it), so the
// geomagnetic monitor may call evaluate() from the cyclic loop.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

namespace GeographicLib {
class MagneticModel;
}

namespace strapdown {

// The field at one place and time, in the model's own units (nT, degrees) and NOAA's axes:
// X north, Y east, Z down.
struct GeomagneticField {
  double declination_deg = 0.0;  // D, east +
  double inclination_deg = 0.0;  // I, down +
  double H_nT = 0.0;             // horizontal intensity
  double F_nT = 0.0;             // total intensity
  double X_nT = 0.0;             // north
  double Y_nT = 0.0;             // east
  double Z_nT = 0.0;             // down
  bool within_time_window = true;    // decimal year inside [min_year, max_year]
  bool within_height_window = true;  // height inside the model's stated range
};

class GeomagneticModel {
 public:
  struct LoadResult {
    std::unique_ptr<GeomagneticModel> model;  // null on failure
    std::string error;                        // names the model and every folder tried
  };

  // Loads NAME.wmm (+ NAME.wmm.cof) from the first folder of `folders` that holds NAME.wmm.
  static LoadResult load(const std::string& name, const std::vector<std::string>& folders);

  ~GeomagneticModel();
  GeomagneticModel(const GeomagneticModel&) = delete;
  GeomagneticModel& operator=(const GeomagneticModel&) = delete;

  // Outside the validity window the model still computes (its secular variation extrapolated);
  // the window flags say so.
  GeomagneticField evaluate(double decimal_year, double lat_deg, double lon_deg, double alt_m) const;

  const std::string& name() const { return name_; }
  const std::string& description() const { return description_; }
  const std::string& file() const { return file_; }
  double min_year() const { return min_year_; }
  double max_year() const { return max_year_; }
  double min_height_m() const { return min_height_m_; }
  double max_height_m() const { return max_height_m_; }

  // How many models this process has loaded (successfully): "the model is loaded once".
  static long load_count() { return load_count_.load(); }

 private:
  GeomagneticModel() = default;
  std::unique_ptr<GeographicLib::MagneticModel> model_;
  std::string name_, description_, file_;
  double min_year_ = 0, max_year_ = 0, min_height_m_ = 0, max_height_m_ = 0;
  static std::atomic<long> load_count_;
};

}  // namespace strapdown
