#include <cstdio>

#include "platform/linux/cli/commands.hpp"

namespace strapdown::cli {

std::optional<NodeConfig> load_config_or_report(const std::string& path) {
  if (path.empty()) return NodeConfig{};
  const ConfigResult result = load_config_file(path);
  for (const std::string& e : result.errors) std::fprintf(stderr, "strapdown: config: %s\n", e.c_str());
  return result.config;
}

}  // namespace strapdown::cli
