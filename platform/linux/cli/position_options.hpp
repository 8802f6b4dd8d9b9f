// Position and date options shared by `simulate`, `replay` and `run`: where the flight is, for the
// geomagnetic model. They override the config's [position].
#pragma once

#include <CLI/CLI.hpp>
#include <optional>

#include "libraries/node_config/node_config.hpp"
#include "platform/linux/cli/number_checks.hpp"

namespace strapdown::cli {

struct PositionOptions {
  std::optional<double> lat_deg;
  std::optional<double> lon_deg;
  std::optional<double> alt_km;
  std::optional<double> decimal_year;

  void add_to(CLI::App& app, const char* what) {
    const std::string suffix = std::string(" (") + what + ")";
    CLI::Option* lat = app.add_option("--lat", lat_deg, "latitude, deg, north +" + suffix)->check(finite_in(-90.0, 90.0));
    CLI::Option* lon = app.add_option("--lon", lon_deg, "longitude, deg, east +" + suffix)->check(finite_in(-360.0, 360.0));
    lat->needs(lon);
    lon->needs(lat);
    app.add_option("--alt-km", alt_km, "height above the WGS84 ellipsoid, km" + suffix)->check(finite_in(-1.0, 1000.0));
    app.add_option("--year", decimal_year, "date as a decimal year, e.g. 2027.5 (default: today)" + suffix)
        ->check(finite_in(1900.0, 2200.0));
  }
  bool has_position() const { return lat_deg.has_value(); }

  void apply(NodeConfig& config) const {
    if (lat_deg && lon_deg) {
      config.position.source = PositionSource::kConfig;
      config.position.lat_deg = *lat_deg;
      config.position.lon_deg = *lon_deg;
    }
    if (alt_km) config.position.alt_m = *alt_km * 1000.0;
    if (decimal_year) config.position.decimal_year = *decimal_year;
  }
};

}  // namespace strapdown::cli
