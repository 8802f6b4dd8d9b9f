// Where the node finds its geomagnetic model on Linux, and today's date as a decimal year.
//
// geomagnetic.model_path set: that folder only. Otherwise, in order:
//   <exe dir>/../magnetic                 the build tree (tools/wmm_to_geographiclib writes it)
//   <exe dir>/../share/strapdown/magnetic an installed node
//   $GEOGRAPHICLIB_MAGNETIC_PATH          a user's models (geographiclib-get-magnetic)
//   GeographicLib's default               $GEOGRAPHICLIB_DATA/magnetic or the compiled default
//   /usr/share/GeographicLib/magnetic     Debian's system folder
// The carried WMM2025 comes first so that the node's default never silently becomes whatever
// copy happens to be installed; a model the project does not carry (igrf13, wmmhr) is found
// further down.
#pragma once

#include <string>
#include <vector>

#include "libraries/geomagnetic_model/geomagnetic_model.hpp"
#include "libraries/node_config/node_config.hpp"

namespace strapdown {

std::vector<std::string> geomagnetic_model_folders(const GeomagneticConfig& config);
GeomagneticModel::LoadResult load_geomagnetic_model(const GeomagneticConfig& config);

// The system clock's UTC date as a decimal year (2027.5 is 2 July 2027, 00:00).
double decimal_year_now();

}  // namespace strapdown
