#pragma once
/// The Hough method one fragment at a time: the set-up of
/// compute_hidden_samples (culling, influence regions, the texture of
/// bitmasks) and, per (triangle, texel), the edge lines looked up and the
/// words ORed, with the edge functions evaluated at the texel
/// (VisibilityOptions::stepped_rows = false) — the arithmetic a fragment
/// shader has. The GLSL reference (libvis/gl) uploads these triangles and
/// constants and computes the same fragments; `validate-gpu --kind hidden`
/// asks it why a bit differs.

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"
#include "vis/bitmask.h"

namespace vis {

namespace detail {
struct Prepared;
}

/// The kernel of compute_hidden_samples' stepped Hough rows (process-wide):
/// kAuto takes the AVX2 form (4 texels per operation) where the CPU has
/// AVX2, kScalar the scalar one. Both give the same bits; the switch exists
/// so that tests and benchmarks can compare them. The initial value is
/// kScalar when the environment variable VISCELL_HOUGH_KERNEL is "scalar".
enum class HoughKernel { kAuto, kScalar };
void set_hough_kernel(HoughKernel kernel);
HoughKernel hough_kernel();
/// Whether this CPU runs the AVX2 kernel (kAuto uses it).
bool hough_avx2_available();

class HoughFragments {
 public:
  /// Arguments as for compute_hidden_samples (the same checks); options.method
  /// must be kHough (kInvalidArgument otherwise). `samples` (and the heights)
  /// must outlive the object.
  static geom::Result<std::unique_ptr<HoughFragments>> create(const geom::Mesh& mesh, const Patch& source,
                                                              std::span<const SourceSample> samples,
                                                              const Patch& receiver, int width, int height,
                                                              const VisibilityOptions& options);
  ~HoughFragments();
  HoughFragments(const HoughFragments&) = delete;
  HoughFragments& operator=(const HoughFragments&) = delete;

  /// Triangles rasterized (after culling), in mesh order.
  size_t size() const;
  uint32_t mesh_triangle(size_t k) const;
  const std::array<geom::Vec3d, 3>& vertices(size_t k) const;
  /// Triangle k's influence region: its box in pixels (margin included) and
  /// whether it is the whole receiver (a triangle reaching the source's height).
  struct Region {
    double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
    bool unbounded = false;
  };
  Region region(size_t k) const;
  /// Whether texel (x, y) is in triangle k's rasterized region (the bound of the options).
  bool covers(size_t k, int x, int y) const;

  /// An edge line looked up: the samples p = (u − ½, v − ½) with
  /// nx·p_x + ny·p_y ≤ c, table texel (theta, r).
  struct Line {
    double nx = 0, ny = 0, c = 0;
    int theta = 0, r = 0;
  };
  struct Fragment {
    bool slab = false;    ///< the slab path (else the triangle clipped to the slab)
    int w0 = 0, w1 = -1;  ///< words ORed (none when w0 > w1)
    int lines = 0;
    std::array<Line, 5> line;
  };
  /// The fragment of triangle k at texel (x, y) (whether or not covered).
  Fragment fragment(size_t k, int x, int y) const;
  /// ORs the fragment's words into `mask` (words() entries).
  void apply(const Fragment& f, uint64_t* mask) const;
  /// The full map: compute_hidden_samples with stepped_rows = false.
  HiddenMap compute(VisibilityStats* stats = nullptr) const;

  int width() const;
  int height() const;
  int words() const;
  size_t num_samples() const;
  const HoughTable& table() const;
  const VisibilityOptions& options() const;
  const PairPoints& points() const;
  const VisibilityStats& setup_stats() const;

  /// What a GPU implementation of these fragments needs besides the
  /// triangles and the table, exactly as the CPU computes them.
  struct Constants {
    Patch source, receiver;                     ///< as given (no decorrelation: the source is not grown)
    std::array<geom::Vec3d, 4> source_corners;  ///< corner, corner + U, at(1, 1), corner + V
    geom::Vec3d ns, wv;                         ///< U × V of the source; v(P) = (P − C)·wv
    double nss = 1, side = 1, slab_margin = 0, scale = 1;
    geom::Vec3d region_normal;  ///< unit receiver normal, towards the source
    double region_h_lo = 0, region_h_hi = 0;
    std::array<int, 64> band_wlo{}, band_whi{};  ///< per v-band of the source, its samples' words
    std::vector<double> boundary_x, boundary_y;  ///< the table's θ boundary directions (T + 1)
  };
  Constants constants() const;

 private:
  HoughFragments();
  std::unique_ptr<detail::Prepared> p_;
};

}  // namespace vis
