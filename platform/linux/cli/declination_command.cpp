// strapdown declination: the geomagnetic model at one place and date, as the node computes it
// (the same model files, the same search path). Outside the model's validity window the values
// are still printed (extrapolated) and marked expired; exit code 0 either way.
#include <cstdio>
#include <string>

#include "platform/linux/cli/commands.hpp"
#include "platform/linux/cli/number_checks.hpp"
#include "platform/linux/geomagnetic_files.hpp"

namespace strapdown::cli {
namespace {

struct DeclinationArgs {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_km = 0.0;
  std::optional<double> decimal_year;
  bool json = false;
  std::string config;
  std::optional<std::string> model_name;
  std::optional<std::string> model_path;
};

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buffer;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

int declination(const DeclinationArgs& a) {
  std::optional<NodeConfig> config = load_config_or_report(a.config);
  if (!config) return kExitBadInput;
  if (a.model_name) config->geomagnetic.model_name = *a.model_name;
  if (a.model_path) config->geomagnetic.model_path = *a.model_path;
  const std::unique_ptr<GeomagneticModel> model = load_model_or_report(*config, "declination");
  if (!model) return kExitBadInput;
  const double year = a.decimal_year ? *a.decimal_year : decimal_year_now();
  const GeomagneticField f = model->evaluate(year, a.lat_deg, a.lon_deg, a.alt_km * 1000.0);
  const bool valid = f.within_time_window && f.within_height_window;
  if (a.json) {
    std::printf(
        "{\"model\": %s, \"description\": %s, \"file\": %s, \"valid_from_year\": %.4f, \"valid_to_year\": %.4f, "
        "\"valid_from_alt_km\": %.3f, \"valid_to_alt_km\": %.3f, \"within_validity\": %s, \"model_expired\": %s, "
        "\"lat_deg\": %.6f, \"lon_deg\": %.6f, \"alt_km\": %.6f, \"decimal_year\": %.6f, "
        "\"declination_deg\": %.6f, \"inclination_deg\": %.6f, \"H_nT\": %.3f, \"F_nT\": %.3f, "
        "\"X_nT\": %.3f, \"Y_nT\": %.3f, \"Z_nT\": %.3f}\n",
        json_string(model->name()).c_str(), json_string(model->description()).c_str(),
        json_string(model->file()).c_str(), model->min_year(), model->max_year(), model->min_height_m() / 1000.0,
        model->max_height_m() / 1000.0, valid ? "true" : "false", f.within_time_window ? "false" : "true", a.lat_deg,
        a.lon_deg, a.alt_km, year, f.declination_deg, f.inclination_deg, f.H_nT, f.F_nT, f.X_nT, f.Y_nT, f.Z_nT);
  } else {
    std::printf("model            %s: %s\n", model->name().c_str(), model->description().c_str());
    std::printf("file             %s\n", model->file().c_str());
    std::printf("validity         %.1f to %.1f (decimal years), %.0f to %.0f km: %s\n", model->min_year(),
                model->max_year(), model->min_height_m() / 1000.0, model->max_height_m() / 1000.0,
                valid ? "within" : (f.within_time_window ? "OUTSIDE (height)" : "OUTSIDE (model_expired)"));
    std::printf("position         lat %.6f deg, lon %.6f deg, alt %.3f km, year %.4f\n", a.lat_deg, a.lon_deg,
                a.alt_km, year);
    std::printf("declination_deg  %.4f\n", f.declination_deg);
    std::printf("inclination_deg  %.4f\n", f.inclination_deg);
    std::printf("H_nT             %.1f\n", f.H_nT);
    std::printf("F_nT             %.1f\n", f.F_nT);
    std::printf("X_nT             %.1f\n", f.X_nT);
    std::printf("Y_nT             %.1f\n", f.Y_nT);
    std::printf("Z_nT             %.1f\n", f.Z_nT);
  }
  if (!f.within_time_window) {
    std::fprintf(stderr, "strapdown declination: %.4f is outside %s's validity window %.1f-%.1f; values extrapolated\n",
                 year, model->name().c_str(), model->min_year(), model->max_year());
  }
  return kExitOk;
}

}  // namespace

Command add_declination(CLI::App& app) {
  auto args = std::make_shared<DeclinationArgs>();
  CLI::App* sub = app.add_subcommand("declination", "the geomagnetic model at a place and date: D, I, H, F, X, Y, Z");
  sub->add_option("--lat", args->lat_deg, "latitude, deg, north +")->required()->check(finite_in(-90.0, 90.0));
  sub->add_option("--lon", args->lon_deg, "longitude, deg, east +")->required()->check(finite_in(-360.0, 360.0));
  sub->add_option("--alt-km", args->alt_km, "height above the WGS84 ellipsoid, km (default 0)")->check(finite_in(-10.0, 10000.0));
  sub->add_option("--year", args->decimal_year, "date as a decimal year, e.g. 2027.5 (default: today)")
      ->check(finite_in(1900.0, 2200.0));
  sub->add_flag("--json", args->json, "one JSON object instead of text");
  sub->add_option("--config", args->config, "configuration file (TOML): [geomagnetic] model_name, model_path");
  sub->add_option("--model", args->model_name, "model name (overrides geomagnetic.model_name), e.g. igrf13, wmmhr");
  sub->add_option("--model-path", args->model_path, "folder holding NAME.wmm (overrides geomagnetic.model_path)");
  return [args] { return declination(*args); };
}

}  // namespace strapdown::cli
