// The OpenMesh 9 bridge behind geom::decimate: import into a TriMesh with
// every refused face counted, QEM decimation (DecimaterT + ModQuadricT,
// optionally ModNormalFlippingT), export of the surviving faces.
// OpenMesh's property containers trip GCC 12's -Wmaybe-uninitialized when
// inlined here; the warning is in OpenMesh's headers, not in this file.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#pragma GCC diagnostic pop

#include <cmath>
#include <exception>
#include <mutex>
#include <new>
#include <numbers>
#include <string>

#include "geom/decimate.h"
#include "geom/vec.h"

namespace geom {
namespace {

struct DoubleTraits : OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec3d Point;
  typedef OpenMesh::Vec3d Normal;
};
using OMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

// TriMesh::add_face reports refused faces on omerr (std::cerr). The library
// never prints, so omerr is muted while we use OpenMesh. omerr is global:
// concurrent imports share the mute through this counter.
class OmerrMute {
 public:
  OmerrMute() {
    std::lock_guard<std::mutex> lock(mutex());
    if (count()++ == 0) {
      was_enabled() = omerr().is_enabled();
      omerr().disable();
    }
  }
  ~OmerrMute() {
    std::lock_guard<std::mutex> lock(mutex());
    if (--count() == 0 && was_enabled()) omerr().enable();
  }
  OmerrMute(const OmerrMute&) = delete;
  OmerrMute& operator=(const OmerrMute&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& count() {
    static int n = 0;
    return n;
  }
  static bool& was_enabled() {
    static bool e = true;
    return e;
  }
};

Result<Mesh> run(const Mesh& in, const DecimateOptions& o, DecimateStats& st) {
  OmerrMute mute;
  Mesh result;
  st.input_triangles = in.triangles.size();
  const size_t nv = in.positions.size();

  OMesh om;
  om.request_vertex_status();
  om.request_edge_status();
  om.request_face_status();
  om.request_face_normals();
  om.reserve(nv, 3 * in.triangles.size() / 2, in.triangles.size());
  for (const Vec3d& p : in.positions) om.add_vertex(OMesh::Point(p[0], p[1], p[2]));

  // Import, in the input's order (OpenMesh's importer order), keeping the
  // first refused and degenerate triangles for the message.
  std::vector<size_t> refused_index;
  int64_t first_degenerate = -1;
  {
    for (size_t t = 0; t < in.triangles.size(); ++t) {
      const Tri& f = in.triangles[t];
      if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) {
        ++st.dropped_degenerate;
        if (first_degenerate < 0) first_degenerate = int64_t(t);
        continue;
      }
      OMesh::FaceHandle fh =
          om.add_face(OMesh::VertexHandle(int(f[0])), OMesh::VertexHandle(int(f[1])), OMesh::VertexHandle(int(f[2])));
      if (!fh.is_valid()) refused_index.push_back(t);
    }
    if (!o.allow_face_loss && (st.dropped_degenerate > 0 || !refused_index.empty())) {
      std::string msg = "OpenMesh's TriMesh cannot hold this mesh as given: " + std::to_string(refused_index.size()) +
                        " triangles would be cut off on duplicated vertices (non-manifold or inconsistently "
                        "oriented edges or vertices)";
      if (!refused_index.empty()) msg += ", the first is triangle " + std::to_string(refused_index[0]);
      msg += "; " + std::to_string(st.dropped_degenerate) + " triangles repeat a vertex index";
      if (first_degenerate >= 0) msg += ", the first is triangle " + std::to_string(first_degenerate);
      msg += " (set allow_face_loss to decimate anyway)";
      return Status(Error::kBadInput, msg);
    }
    // As OpenMesh's importer does: re-add each refused face on fresh copies
    // of its vertices.
    for (size_t t : refused_index) {
      const Tri& f = in.triangles[t];
      OMesh::VertexHandle v[3];
      for (int k = 0; k < 3; ++k) {
        // A copy: add_vertex may reallocate the array the reference points into.
        const OMesh::Point p = om.point(OMesh::VertexHandle(int(f[k])));
        v[k] = om.add_vertex(p);
      }
      st.duplicated_vertices += 3;
      OMesh::FaceHandle fh = om.add_face(v[0], v[1], v[2]);
      if (fh.is_valid()) ++st.duplicated_faces;
      else ++st.dropped_faces;
    }
  }
  om.update_face_normals();

  using Decimater = OpenMesh::Decimater::DecimaterT<OMesh>;
  Decimater dec(om);
  OpenMesh::Decimater::ModQuadricT<OMesh>::Handle quadric;
  dec.add(quadric);
  if (std::isfinite(o.max_quadric_error)) dec.module(quadric).set_max_err(o.max_quadric_error, /*binary=*/false);
  else dec.module(quadric).unset_max_err();
  OpenMesh::Decimater::ModNormalFlippingT<OMesh>::Handle flips;
  if (o.prevent_normal_flips) {
    dec.add(flips);
    dec.module(flips).set_max_normal_deviation(o.max_normal_deviation * 180.0 / geom::kPi);
  }
  if (!dec.initialize()) return Status(Error::kInternal, "OpenMesh's decimater did not initialize");
  st.collapses = dec.decimate_to_faces(0, o.target_triangles);

  // Export the surviving faces; vertices keep their relative order (we do
  // not call garbage_collection, which would permute them).
  std::vector<uint32_t> remap(om.n_vertices(), UINT32_MAX);
  for (OMesh::FaceHandle fh : om.faces()) {
    if (om.status(fh).deleted()) continue;
    for (OMesh::VertexHandle vh : om.fv_range(fh)) remap[size_t(vh.idx())] = 0;
  }
  uint32_t next = 0;
  for (size_t i = 0; i < remap.size(); ++i)
    if (remap[i] == 0) {
      remap[i] = next++;
      const OMesh::Point& p = om.point(OMesh::VertexHandle(int(i)));
      result.positions.push_back({p[0], p[1], p[2]});
    }
  for (OMesh::FaceHandle fh : om.faces()) {
    if (om.status(fh).deleted()) continue;
    Tri t{};
    int k = 0;
    for (OMesh::VertexHandle vh : om.fv_range(fh)) t[k++] = remap[size_t(vh.idx())];
    result.triangles.push_back(t);
  }
  st.output_triangles = result.triangles.size();
  st.reached_target = o.target_triangles > 0 && st.output_triangles <= o.target_triangles;
  return result;
}

}  // namespace

Result<Mesh> decimate(const Mesh& mesh, const DecimateOptions& o, DecimateStats* stats) {
  if (o.target_triangles == 0 && !std::isfinite(o.max_quadric_error))
    return Status(Error::kInvalidArgument, "decimate needs a triangle target or a finite error bound");
  if (std::isnan(o.max_quadric_error) || o.max_quadric_error < 0)
    return Status(Error::kInvalidArgument, "the quadric error bound must be >= 0");
  if (o.prevent_normal_flips && !(o.max_normal_deviation > 0 && o.max_normal_deviation <= geom::kPi))
    return Status(Error::kInvalidArgument, "the normal deviation bound must be in (0, pi] radians");
  const size_t nv = mesh.positions.size();
  if (nv >= size_t(INT32_MAX) || mesh.triangles.size() >= size_t(INT32_MAX))
    return Status(Error::kResourceLimit, "the mesh is too large for OpenMesh (int handles)");
  for (size_t i = 0; i < nv; ++i)
    for (double c : mesh.positions[i])
      if (!std::isfinite(c))
        return Status(Error::kInvalidArgument, "vertex " + std::to_string(i) + " has a non-finite coordinate");
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (uint32_t v : mesh.triangles[t])
      if (v >= nv)
        return Status(Error::kInvalidArgument, "triangle " + std::to_string(t) + " uses vertex " + std::to_string(v) +
                                                   " but there are " + std::to_string(nv) + " vertices");
  try {
    DecimateStats st;
    auto out = run(mesh, o, st);
    if (stats) *stats = st;
    return out;
  } catch (const std::bad_alloc&) {
    return Status(Error::kResourceLimit, "out of memory while decimating");
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("OpenMesh: ") + e.what());
  } catch (...) {
    return Status(Error::kInternal, "OpenMesh threw an unknown exception");
  }
}

}  // namespace geom
