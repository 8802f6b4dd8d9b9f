#include "libraries/can_frames/can_frames.hpp"

namespace strapdown::can {

std::span<const MessageSpec> profile_messages(Profile profile) {
  if (profile == Profile::kCanfix) return fix::kMessages;
  return cas::kMessages;
}

const MessageSpec* find_message(Profile profile, std::uint32_t id) {
  for (const MessageSpec& m : profile_messages(profile)) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

std::optional<Profile> profile_from_name(std::string_view name) {
  if (name == "canaerospace") return Profile::kCanaerospace;
  if (name == "canfix") return Profile::kCanfix;
  return std::nullopt;
}

std::string_view profile_name(Profile profile) {
  return profile == Profile::kCanfix ? "canfix" : "canaerospace";
}

BusLoad profile_bus_load(Profile profile) { return bus_load(profile_messages(profile)); }

}  // namespace strapdown::can
