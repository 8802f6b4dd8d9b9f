// bounded_file: reads a file the node takes in whole (the config, a DBC) with a size limit.
// A path can name anything: a folder, /dev/zero, /dev/urandom, a FIFO nobody closes. Such a
// "file" must be an error naming it, never a read that fills memory or never ends; a limit far
// above any real file of its kind keeps that true for every path.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace strapdown {

// The text of `path`, or nullopt with `error` set: "cannot read WHAT 'PATH': REASON", "WHAT
// 'PATH' is a folder, not a file", "WHAT 'PATH' is larger than N bytes: not a WHAT". `what`
// names the kind of file in messages ("config file", "DBC file"). Reads at most max_bytes + 1.
std::optional<std::string> read_bounded_file(const std::string& path, std::size_t max_bytes, const std::string& what,
                                             std::string& error);

}  // namespace strapdown
