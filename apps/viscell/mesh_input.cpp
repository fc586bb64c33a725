// Input mesh reading shared by the commands.
#include "mesh_input.h"

#include <filesystem>
#include <fstream>
#include <future>

#include "geom/file_util.h"
#include "geom/stopwatch.h"

namespace cli {

geom::Result<geom::Mesh> read_input_mesh(Run& run, const std::string& path, const std::string& in_format,
                                         bool allow_empty) {
  StageTimer timer(run, "read");
  geom::ReadOptions ro;
  ro.allow_empty = allow_empty;
  if (!in_format.empty()) {
    auto f = geom::parse_mesh_format(in_format);
    if (!f) return for_flag("--in-format", f.status());
    ro.format = *f;
  } else if (path == "-") {
    return geom::Status(geom::Error::kInvalidArgument, "reading standard input needs --in-format");
  } else if (geom::format_from_path(path) == geom::MeshFormat::kAuto) {
    return geom::Status(geom::Error::kBadInput,
                        "unknown mesh format '." + geom::lower_extension(path) +
                            "' (supported: " + geom::mesh_format_list() + "; --in-format overrides)",
                        geom::FileLoc{path});
  }
  // The file is held in memory while parsed; the mesh takes about as much
  // again for binary formats and less for text: refuse early, before reading.
  std::error_code ec;
  if (path != "-") {
    uint64_t size = std::filesystem::file_size(path, ec);
    // A .gz is held compressed and decompressed: its trailer gives the size (mod 2^32).
    if (!ec && size >= 4 && geom::lower_extension(path) == "gz") {
      std::ifstream in(path, std::ios::binary);
      unsigned char t[4] = {0, 0, 0, 0};
      in.seekg(-4, std::ios::end);
      if (in.read(reinterpret_cast<char*>(t), 4))
        size += uint64_t(t[0]) | uint64_t(t[1]) << 8 | uint64_t(t[2]) << 16 | uint64_t(t[3]) << 24;
    }
    if (!ec) VISCELL_RETURN_IF_ERROR(run.check_memory(3 * size, "reading '" + path + "'"));
  }
  // Mapped, not copied: a copy into fresh memory costs about as much as the parse (page faults).
  auto bytes = geom::map_file(path, ro.max_file_bytes);
  if (!bytes) return bytes.status();
  const std::string_view view = bytes->view();
  // Hashed on another thread while the file is parsed (a future: joined even if parsing throws).
  auto hasher = std::async(std::launch::async, [view] { return sha256_hex(view); });
  std::vector<geom::Warning> warnings;
  ro.warnings = &warnings;
  geom::Stopwatch parse_clock;
  auto mesh = geom::parse_mesh(view, path == "-" ? "<stdin>" : path, ro);
  run.add_timing("parse", parse_clock.ms());  // within "read", which also waits for the hash
  const std::string sha256 = hasher.get();
  if (bytes->changed_since_mapped())
    return geom::Status(geom::Error::kIo, "the file changed while it was being read: run the command again",
                        geom::FileLoc{path});
  run.add_input(path, view, sha256);
  for (const geom::Warning& w : warnings) run.warn(w);
  return mesh;
}

void add_mesh_input(CLI::App& app, const std::string& name, std::string& path, std::string& in_format,
                    const std::string& what) {
  app.add_option(
         name, path,
         what + " (" + geom::mesh_format_list() + ", also gzip-compressed as NAME.EXT.gz; - for standard input)")
      ->required();
  add_in_format_option(app, in_format);
}

void add_in_format_option(CLI::App& app, std::string& in_format) {
  app.add_option("--in-format", in_format, "input format, overriding the extension (" + geom::mesh_format_list() + ")")
      ->check(CLI::IsMember(geom::enum_names(geom::kMeshFormatNames)));
}

}  // namespace cli
