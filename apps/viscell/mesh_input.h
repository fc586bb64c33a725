#pragma once
// Reading a command's input mesh: bytes once (for the sha256 in the report),
// then parsing, timed as the "read" stage.

#include <string>

#include "cli.h"
#include "geom/io.h"
#include "geom/mesh.h"

namespace cli {

/// `in_format` is "" (from the extension) or a format name ("obj", ...).
geom::Result<geom::Mesh> read_input_mesh(Run& run, const std::string& path, const std::string& in_format,
                                         bool allow_empty = false);

/// Adds --in-format to a command.
void add_in_format_option(CLI::App& app, std::string& in_format);
/// Adds the required mesh positional `name` (described as `what`, followed
/// by the formats) and --in-format.
void add_mesh_input(CLI::App& app, const std::string& name, std::string& path, std::string& in_format,
                    const std::string& what = "input mesh");

}  // namespace cli
