// bench/mesh_read: the text readers in MB/s on 2 threads, next to the
// line-by-line (record-by-record) reader they replace and a memcpy of the same bytes, in one
// run (medians). Usage: mesh_read_bench [--reps N] [FILE ...]; without
// files, the OBJ meshes of shared/data.
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "geom/file_util.h"
#include "geom/io.h"
#include "geom/stopwatch.h"
#include "internal/formats.h"
#include "internal/obj_parts.h"

namespace {

template <class F>
double median_ms(int reps, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    geom::Stopwatch c;
    f();
    t.push_back(c.ms());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int reps = 5;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
    else files.push_back(argv[i]);
  }
  if (files.empty())
    for (const char* f : {"scans/dragon_vrip.ply.gz", "scans/dragon_vrip_res2.ply", "scans/armadillo.obj",
                          "scans/nefertiti.obj", "scenes/sponza_dabrovic.obj"})
      files.push_back(std::string(VISCELL_SHARED_DATA) + "/" + f);
  std::printf("## Text mesh readers, median of %d (parse only: the file is in memory)\n\n", reps);
  std::printf(
      "| file | MB | triangles | parallel ms | MB/s | line-by-line ms | MB/s | line / parallel | memcpy MB/s |\n"
      "|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& path : files) {
    auto bytes = geom::read_file(path);
    if (!bytes) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), bytes.status().message().c_str());
      return 2;
    }
    const double mb = double(bytes->size()) / 1e6;
    const geom::MeshFormat f = geom::format_from_path(path);
    size_t tris = 0, tris_lines = 0;
    const double fast = median_ms(reps, [&] {
      std::vector<geom::Warning> w;
      auto m = f == geom::MeshFormat::kObj   ? geom::detail::parse_obj(*bytes, path, w)
               : f == geom::MeshFormat::kPly ? geom::detail::parse_ply(*bytes, path, w)
               : f == geom::MeshFormat::kOff ? geom::detail::parse_off(*bytes, path)
                                             : geom::parse_mesh(*bytes, path, geom::ReadOptions{});
      tris = m ? m->triangles.size() : 0;
    });
    double lines = -1;
    if (f == geom::MeshFormat::kObj)
      lines = median_ms(reps, [&] {
        auto p = geom::detail::parse_obj_parts_by_lines(*bytes, path);
        tris_lines = p ? p->m.triangles.size() : 0;
      });
    if (f == geom::MeshFormat::kPly)
      lines = median_ms(reps, [&] {
        std::vector<geom::Warning> w;
        auto m = geom::detail::parse_ply(*bytes, path, w, 0);  // the record-by-record reader
        tris_lines = m ? m->triangles.size() : 0;
      });
    if (f == geom::MeshFormat::kOff)
      lines = median_ms(reps, [&] {
        auto m = geom::detail::parse_off(*bytes, path, 0);  // the line-by-line reader
        tris_lines = m ? m->triangles.size() : 0;
      });
    std::string copy(bytes->size(), '\0');
    const double cp = median_ms(reps, [&] { std::memcpy(copy.data(), bytes->data(), bytes->size()); });
    if (lines >= 0 && tris_lines != tris) {
      std::fprintf(stderr, "%s: %zu triangles, the line reader %zu\n", path.c_str(), tris, tris_lines);
      return 3;
    }
    std::printf("| %s | %.1f | %zu | %.1f | %.0f | ", path.substr(path.rfind('/') + 1).c_str(), mb, tris, fast,
                mb / fast * 1e3);
    if (lines >= 0) std::printf("%.1f | %.0f | %.2f× | ", lines, mb / lines * 1e3, lines / fast);
    else std::printf("— | — | — | ");
    std::printf("%.0f |\n", mb / cp * 1e3);
  }
  return 0;
}
