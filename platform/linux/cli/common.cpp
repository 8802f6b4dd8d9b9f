#include <cstdio>

#include "interfaces/units.hpp"
#include "platform/linux/cli/commands.hpp"
#include "platform/linux/geomagnetic_files.hpp"

namespace strapdown::cli {

std::string ahrs_summary(const Ahrs::Counters& c) {
  if (c.alignments == 0) return "";
  char line[400];
  std::snprintf(line, sizeof line,
                "AHRS: %u alignments (%u after a gyro/field disagreement, %u gaps), %u gyro-fault samples, %u gravity "
                "directions refused; field-drift bias updates %u, refused %u, reopened %u; compass disagreements %u; realigned on the averaged level %u",
                c.alignments, c.gyro_field_disagreements, c.gaps, c.gyro_fault_samples, c.gravity_rejected_samples,
                c.field_drift_updates, c.field_drift_refused, c.field_drift_reopened, c.compass_disagreements, c.level_disagreements);
  return line;
}

std::optional<NodeConfig> load_config_or_report(const std::string& path) {
  if (path.empty()) return NodeConfig{};
  const ConfigResult result = load_config_file(path);
  for (const std::string& e : result.errors) std::fprintf(stderr, "strapdown: config: %s\n", e.c_str());
  return result.config;
}

void resolve_position_date(NodeConfig& config) {
  if (config.position.decimal_year == 0.0) config.position.decimal_year = decimal_year_now();
}

std::unique_ptr<GeomagneticModel> load_model_or_report(const NodeConfig& config, const char* command) {
  GeomagneticModel::LoadResult loaded = load_geomagnetic_model(config.geomagnetic);
  if (!loaded.model) std::fprintf(stderr, "strapdown %s: %s\n", command, loaded.error.c_str());
  return std::move(loaded.model);
}

void simulate_field_at_position(const GeomagneticModel& model, NodeConfig& config) {
  const PositionConfig& p = config.position;
  const GeomagneticField f = model.evaluate(p.decimal_year, p.lat_deg, p.lon_deg, p.alt_m);
  config.sim.field_total_G = f.F_nT / kNtPerGauss;
  config.sim.dip_deg = f.inclination_deg;
  config.sim.declination_deg = f.declination_deg;
}

}  // namespace strapdown::cli
