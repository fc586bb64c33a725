// The TetGen 1.5 bridge behind geom::tetrahedralize: input checks, the PLC
// handed to TetGen, its thrown int codes turned into Status.

// TetGen 1.5.0 (Debian's libtet 1.5.0) fails with a double free on every
// error: terminatetetgen() frees the mesh and throws, then the unwinding
// runs ~tetgenmesh(), which frees it again (meshpy issue 21, pyvista/tetgen
// PR 108). libtet calls terminatetetgen() through its PLT, so we interpose a
// definition that only throws: the destructor then frees the mesh once. The
// header's inline version is renamed out of the way while it is included.
// This needs the definition to stay visible to the dynamic linker (no
// -fvisibility=hidden on it); the self-intersection tests crash otherwise.
#define terminatetetgen viscell_unused_header_terminatetetgen
#include <tetgen.h>
#undef terminatetetgen

void terminatetetgen(tetgenmesh* /*mesh*/, int code) { throw code; }

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <new>
#include <string>
#include <unordered_map>

#include "geom/tetrahedralize.h"

namespace geom {
namespace {

// TetGen's terminatetetgen() codes (tetgen.h), as Status.
Status tetgen_error(int code) {
  switch (code) {
    case 1: return Status(Error::kResourceLimit, "TetGen ran out of memory");
    case 2: return Status(Error::kInternal, "TetGen reported an internal error");
    case 3: return Status(Error::kBadInput, "TetGen found a self-intersection in the surface");
    case 4:
      return Status(Error::kBadInput,
                    "TetGen found a very small input feature (a feature below its tolerance, e.g. almost "
                    "coincident vertices or a needle triangle)");
    case 5: return Status(Error::kBadInput, "TetGen found two very close (almost coplanar and overlapping) facets");
    case 10: return Status(Error::kBadInput, "TetGen rejected the input (an input error, e.g. duplicated faces)");
    default: return Status(Error::kInternal, "TetGen failed with code " + std::to_string(code));
  }
}

// Every undirected edge must be used exactly twice.
Status check_closed(const Mesh& m) {
  std::unordered_map<uint64_t, uint32_t> uses;
  uses.reserve(m.triangles.size() * 2);
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      uint64_t a = t[k], b = t[(k + 1) % 3];
      if (a > b) std::swap(a, b);
      ++uses[(a << 32) | b];
    }
  size_t boundary = 0, non_manifold = 0;
  for (const auto& [edge, n] : uses) {
    boundary += n == 1;
    non_manifold += n > 2;
  }
  if (boundary || non_manifold)
    return Status(Error::kBadInput, "the surface is not closed: " + std::to_string(boundary) + " boundary and " +
                                        std::to_string(non_manifold) + " non-manifold edges");
  return Status::ok();
}

// TetGen prints some diagnostics with printf even under 'Q' (the pair of
// facets that intersect, for one). The library never prints, so stdout is
// pointed at a temporary file while TetGen runs and what it wrote is kept
// for the error message.
class StdoutCapture {
 public:
  StdoutCapture() {
    std::fflush(stdout);
    file_ = std::tmpfile();
    if (!file_) return;
    saved_ = dup(STDOUT_FILENO);
    if (saved_ < 0 || dup2(fileno(file_), STDOUT_FILENO) < 0) {
      if (saved_ >= 0) close(saved_);
      saved_ = -1;
    }
  }
  ~StdoutCapture() { finish(); }
  StdoutCapture(const StdoutCapture&) = delete;
  StdoutCapture& operator=(const StdoutCapture&) = delete;

  /// Restores stdout and returns what was written, on one line, shortened.
  std::string finish() {
    std::string text;
    if (saved_ >= 0) {
      std::fflush(stdout);
      dup2(saved_, STDOUT_FILENO);
      close(saved_);
      saved_ = -1;
      std::rewind(file_);
      char buf[512];
      size_t n;
      while ((n = std::fread(buf, 1, sizeof buf, file_)) > 0 && text.size() < 4096) text.append(buf, n);
    }
    if (file_) std::fclose(file_);
    file_ = nullptr;
    std::string line;
    for (char c : text) {
      if (c == '\n' || c == '\r' || c == '\t') c = ' ';
      if (c == ' ' && (line.empty() || line.back() == ' ')) continue;
      line += c;
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    if (line.size() > 400) line = line.substr(0, 400) + "...";
    return line;
  }

 private:
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

std::mutex& tetgen_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

double tet_signed_volume(const TetMesh& mesh, size_t i) {
  const auto& t = mesh.tets[i];
  const Vec3d& a = mesh.points[t[0]];
  const Vec3d& b = mesh.points[t[1]];
  const Vec3d& c = mesh.points[t[2]];
  const Vec3d& d = mesh.points[t[3]];
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
          u[2] * (v[0] * w[1] - v[1] * w[0])) /
         6.0;
}

double tet_volume_sum(const TetMesh& mesh) {
  double s = 0;
  for (size_t i = 0; i < mesh.tets.size(); ++i) s += std::fabs(tet_signed_volume(mesh, i));
  return s;
}

Result<TetMesh> tetrahedralize(const Mesh& surface, const TetOptions& o) {
  const size_t nv = surface.positions.size(), nt = surface.triangles.size();
  if (o.quality && !(o.max_radius_edge_ratio > 1.0 && std::isfinite(o.max_radius_edge_ratio)))
    return Status(Error::kInvalidArgument, "the radius-edge bound must be a finite number > 1");
  if (!(o.max_volume >= 0 && std::isfinite(o.max_volume)))
    return Status(Error::kInvalidArgument, "the maximum tet volume must be finite and >= 0");
  if (nv > size_t(INT32_MAX) / 3 || nt > size_t(INT32_MAX))
    return Status(Error::kResourceLimit, "the surface is too large for TetGen (int indices)");
  for (size_t i = 0; i < nv; ++i)
    for (double c : surface.positions[i])
      if (!std::isfinite(c))
        return Status(Error::kInvalidArgument, "vertex " + std::to_string(i) + " has a non-finite coordinate");
  for (size_t t = 0; t < nt; ++t) {
    const Tri& f = surface.triangles[t];
    for (uint32_t v : f)
      if (v >= nv)
        return Status(Error::kInvalidArgument, "triangle " + std::to_string(t) + " uses vertex " + std::to_string(v) +
                                                   " but there are " + std::to_string(nv) + " vertices");
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2])
      return Status(Error::kBadInput, "triangle " + std::to_string(t) + " repeats a vertex index");
  }
  if (nt < 4) return Status(Error::kBadInput, "a closed surface needs at least 4 triangles");
  VISCELL_RETURN_IF_ERROR(check_closed(surface));

  // p: PLC; z: 0-based indices; Q: quiet; J: keep unused input vertices so
  // the first points of the output are the input's, in order.
  std::string switches = "pzQJ";
  if (o.preserve_surface) switches += "Y";
  if (o.quality) switches += "q";
  if (o.max_volume > 0) switches += "a1";

  try {
    tetgenio in, out;
    in.firstnumber = 0;
    in.numberofpoints = int(nv);
    in.pointlist = new REAL[3 * nv];
    for (size_t i = 0; i < nv; ++i)
      for (int a = 0; a < 3; ++a) in.pointlist[3 * i + a] = surface.positions[i][a];
    in.numberoffacets = int(nt);
    in.facetlist = new tetgenio::facet[nt];
    for (size_t t = 0; t < nt; ++t) {
      tetgenio::facet& f = in.facetlist[t];
      tetgenio::init(&f);
      f.numberofpolygons = 1;
      f.polygonlist = new tetgenio::polygon[1];
      tetgenio::init(&f.polygonlist[0]);
      f.polygonlist[0].numberofvertices = 3;
      f.polygonlist[0].vertexlist = new int[3];
      for (int k = 0; k < 3; ++k) f.polygonlist[0].vertexlist[k] = int(surface.triangles[t][k]);
    }

    tetgenbehavior b;
    std::vector<char> sw(switches.begin(), switches.end());
    sw.push_back('\0');
    if (!b.parse_commandline(sw.data())) return Status(Error::kInternal, "TetGen refused the switches " + switches);
    // The numbers are set after parsing, so no text formatting can round them.
    if (o.quality) b.minratio = o.max_radius_edge_ratio;
    if (o.max_volume > 0) b.maxvolume = o.max_volume;

    {
      std::lock_guard<std::mutex> lock(tetgen_mutex());
      StdoutCapture capture;
      try {
        ::tetrahedralize(&b, &in, &out);
      } catch (int code) {
        Status s = tetgen_error(code);
        const std::string said = capture.finish();
        return said.empty() ? s : Status(s.error(), s.message() + " (TetGen: " + said + ")");
      }
    }

    if (out.numberofcorners != 4)
      return Status(Error::kInternal, "TetGen returned tets with " + std::to_string(out.numberofcorners) + " corners");
    if (out.numberofpoints < int(nv))
      return Status(Error::kInternal, "TetGen returned fewer points than the input has");
    TetMesh mesh;
    mesh.input_points = nv;
    mesh.points.resize(size_t(out.numberofpoints));
    for (size_t i = 0; i < mesh.points.size(); ++i)
      mesh.points[i] = {out.pointlist[3 * i], out.pointlist[3 * i + 1], out.pointlist[3 * i + 2]};
    mesh.tets.resize(size_t(out.numberoftetrahedra));
    for (size_t t = 0; t < mesh.tets.size(); ++t)
      for (int k = 0; k < 4; ++k) {
        const int v = out.tetrahedronlist[4 * t + k];
        if (v < 0 || v >= out.numberofpoints)
          return Status(Error::kInternal, "TetGen returned a tet corner out of range");
        mesh.tets[t][k] = uint32_t(v);
      }
    return mesh;
  } catch (int code) {
    return tetgen_error(code);
  } catch (const std::bad_alloc&) {
    return Status(Error::kResourceLimit, "out of memory while tetrahedralizing");
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("TetGen: ") + e.what());
  } catch (...) {
    return Status(Error::kInternal, "TetGen threw an unknown exception");
  }
}

}  // namespace geom
