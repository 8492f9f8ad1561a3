#include "metrics/signed_distance.hpp"

#include <embree3/rtcore.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace unihm {
namespace {

using Vec3d = Eigen::Vector3d;

// One Embree device for the process: creating a device starts its thread pool, so it is shared.
RTCDevice embree_device() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice(nullptr);
    if (!d) throw std::runtime_error("Embree: rtcNewDevice failed (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
    return d;
  }();
  return device;
}

// Squared distance from p to triangle (a, b, c): the Voronoi-region walk of Ericson, Real-Time
// Collision Detection 5.1.5, in double so that distances are exact to float precision.
double point_triangle_distance2(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();  // vertex a
  const Vec3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();  // vertex b
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (ap - (d1 / (d1 - d3)) * ab).squaredNorm();  // edge ab
  const Vec3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();  // vertex c
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (ap - (d2 / (d2 - d6)) * ac).squaredNorm();  // edge ac
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (bp - ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)).squaredNorm();  // edge bc
  const double denom = va + vb + vc;
  if (!(denom > 0)) {  // zero-area triangle that slipped through: nearest of its three edges
    auto seg = [&](const Vec3d& s, const Vec3d& e) {
      const Vec3d se = e - s;
      const double len2 = se.squaredNorm();
      const double t = len2 > 0 ? std::clamp(se.dot(p - s) / len2, 0.0, 1.0) : 0.0;
      return (p - s - t * se).squaredNorm();
    };
    return std::min({seg(a, b), seg(b, c), seg(a, c)});
  }
  const double v = vb / denom, w = vc / denom;
  return (ap - v * ab - w * ac).squaredNorm();  // face interior
}

// Fixed ray directions (no RNG): a Fibonacci sphere of n points turned by a fixed rotation with
// irrational angles, so no direction is parallel to an axis or to another's mirror image.
}  // namespace

std::vector<Vec3d> parity_ray_directions(int n) {
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(0.5773502691896258, Vec3d(0.2672612419124244, 0.5345224838248488, 0.8017837257372732)) *
                                Eigen::AngleAxisd(1.0471975511965976 / 3.1622776601683795, Vec3d::UnitX()))
                                   .toRotationMatrix();
  std::vector<Vec3d> dirs;
  for (int k = 0; k < n; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / n, r = std::sqrt(std::max(0.0, 1.0 - z * z));
    dirs.push_back((turn * Vec3d(r * std::cos(golden * k + 0.3), r * std::sin(golden * k + 0.3), z)).normalized());
  }
  return dirs;
}

namespace {

struct RayHit {
  double t;
  int side;  // +1 leaving through the outward face, -1 entering
  unsigned prim;
};

// The scene and what the callbacks read; Impl is this (the callbacks below cannot name a private type).
struct FieldCore {
  TriangleMesh mesh;
  MeshTopology topology;
  std::vector<float> vertex_buffer;  // (V + 1) x 3: Embree reads 16 bytes at the last vertex
  std::vector<unsigned> index_buffer;
  std::vector<Vec3d> normals;  // unnormalised face normals (b - a) x (c - a), orientation of the mesh
  double hit_merge_eps = 0;
  float first_query_radius = 0;  // mean edge length: where the hint searches start
  // Hint grid: for each cell centre, the nearest face. Distance from a query point to its cell's
  // face bounds the answer from above, so one tight rtcPointQuery finds the exact nearest face.
  Eigen::Vector3d hint_min = Eigen::Vector3d::Zero();
  double hint_cell = 1;
  Eigen::Array3i hint_dims = Eigen::Array3i::Ones();
  std::vector<unsigned> hint_face;
  RTCScene scene = nullptr;

  FieldCore() = default;
  FieldCore(const FieldCore&) = delete;
  FieldCore& operator=(const FieldCore&) = delete;
  ~FieldCore() {
    if (scene) rtcReleaseScene(scene);
  }
  Vec3d vertex(unsigned face, int k) const { return mesh.vertices.row(index_buffer[3 * face + k]).cast<double>(); }
  void build();
  void build_hints();
  double closest_distance(const float* p, float cap) const;
  unsigned nearest_face_growing(const Vec3d& p) const;
  bool inside_parity(const float* p, const std::vector<Vec3d>& dirs, std::vector<RayHit>& hits) const;
  bool inside_winding(const float* p) const;
};

struct PointQueryState {
  const FieldCore* impl;
  Vec3d p;
  double best2;
  unsigned best_face = 0;
};

// Embree calls this for every triangle whose bounds meet the query sphere; shrinking the radius
// prunes the rest. The radius is rounded up so that float rounding never culls a closer triangle.
bool closest_point_callback(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<PointQueryState*>(args->userPtr);
  const unsigned f = args->primID;
  const double d2 = point_triangle_distance2(s->p, s->impl->vertex(f, 0), s->impl->vertex(f, 1), s->impl->vertex(f, 2));
  if (d2 >= s->best2) return false;
  s->best2 = d2;
  s->best_face = f;
  const float r = std::nextafter(static_cast<float>(std::sqrt(d2)), std::numeric_limits<float>::infinity());
  if (r < args->query->radius) {
    args->query->radius = r;
    return true;
  }
  return false;
}

// The intersect context is the first member so the filter can recover the whole struct.
struct ParityContext {
  RTCIntersectContext context;
  const FieldCore* impl;
  Vec3d origin, dir;
  std::vector<RayHit>* hits;
};

// Records every hit (distance along the ray from the triangle's own plane, side from its normal)
// and rejects it, so traversal goes on to the end of the ray.
void record_and_reject(const RTCFilterFunctionNArguments* args) {
  auto* rc = reinterpret_cast<ParityContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    args->valid[i] = 0;
    const unsigned f = RTCHitN_primID(args->hit, args->N, i);
    const Vec3d& n = rc->impl->normals[f];
    const double nd = n.dot(rc->dir);
    if (nd == 0) continue;  // ray in the plane of the face (or a zero-area face): not a crossing
    const double t = n.dot(rc->impl->vertex(f, 0) - rc->origin) / nd;
    rc->hits->push_back({t, nd > 0 ? 1 : -1, f});
  }
}

// Crossings along one ray: hits at the same distance (a ray through an edge or vertex meets every
// face there) are one group; a group counts when its faces agree on a side (a true crossing) and
// not when they cancel (the ray grazes a silhouette edge).
int count_crossings(std::vector<RayHit>& hits, double eps) {
  std::sort(hits.begin(), hits.end(), [](const RayHit& a, const RayHit& b) { return a.t != b.t ? a.t < b.t : a.prim < b.prim; });
  int crossings = 0;
  for (std::size_t s = 0; s < hits.size();) {
    int net = 0;
    std::size_t e = s;
    for (; e < hits.size() && hits[e].t - hits[s].t < eps; ++e)
      if (e == s || hits[e].prim != hits[e - 1].prim) net += hits[e].side;  // same face twice: once
    crossings += net != 0;
    s = e;
  }
  return crossings;
}


void FieldCore::build() {
  const Eigen::Index nv = mesh.vertices.rows(), nf = mesh.faces.rows();
  vertex_buffer.assign(3 * (nv + 1), 0.0f);
  std::copy(mesh.vertices.data(), mesh.vertices.data() + 3 * nv, vertex_buffer.begin());
  index_buffer.assign(mesh.faces.data(), mesh.faces.data() + 3 * nf);
  normals.resize(nf);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Vec3d a = vertex(f, 0), b = vertex(f, 1), c = vertex(f, 2);
    normals[f] = (b - a).cross(c - a);
  }
  const Eigen::Vector3f extent = mesh.vertices.colwise().maxCoeff() - mesh.vertices.colwise().minCoeff();
  hit_merge_eps = 1e-6 * std::max(1e-3, static_cast<double>(extent.norm()));
  double edge_sum = 0;
  for (Eigen::Index f = 0; f < nf; ++f) edge_sum += (vertex(f, 1) - vertex(f, 0)).norm() + (vertex(f, 2) - vertex(f, 1)).norm();
  first_query_radius = static_cast<float>(std::max(edge_sum / (2.0 * nf), 1e-6 * std::max(1e-3, static_cast<double>(extent.norm()))));

  scene = rtcNewScene(embree_device());
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  RTCGeometry geom = rtcNewGeometry(embree_device(), RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertex_buffer.data(), 0,
                             3 * sizeof(float), static_cast<size_t>(nv));
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, index_buffer.data(), 0,
                             3 * sizeof(unsigned), static_cast<size_t>(nf));
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);
  const RTCError err = rtcGetDeviceError(embree_device());
  if (err != RTC_ERROR_NONE) throw std::runtime_error("Embree: building the scene failed (error " + std::to_string(err) + ")");
  build_hints();
}

// Nearest face by growing radii from the mean edge length (used once per hint cell): a query that
// meets any face within r has seen every face within r, so the answer is exact.
unsigned FieldCore::nearest_face_growing(const Vec3d& p) const {
  PointQueryState state{this, p, std::numeric_limits<double>::infinity()};
  RTCPointQueryContext context;
  const float inf = std::numeric_limits<float>::infinity();
  for (float r = first_query_radius;; r *= 2.0f) {
    const float best = std::isinf(state.best2) ? r : std::nextafter(static_cast<float>(std::sqrt(state.best2)), inf);
    RTCPointQuery query{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 0.0f, std::min(r, best)};
    rtcInitPointQueryContext(&context);
    rtcPointQuery(scene, &query, &context, closest_point_callback, &state);
    if (state.best2 <= static_cast<double>(r) * r || std::isinf(r)) break;
  }
  return state.best_face;
}

// Cubic cells over the bounding box (1/32 of its largest side), nearest face of every cell centre.
void FieldCore::build_hints() {
  const Eigen::Vector3d lo = mesh.vertices.colwise().minCoeff().cast<double>().transpose();
  const Eigen::Vector3d hi = mesh.vertices.colwise().maxCoeff().cast<double>().transpose();
  hint_cell = std::max((hi - lo).maxCoeff() / 32.0, 1e-6);
  hint_min = lo;
  for (int a = 0; a < 3; ++a) hint_dims[a] = std::max(1, static_cast<int>(std::ceil((hi[a] - lo[a]) / hint_cell)));
  hint_face.assign(static_cast<std::size_t>(hint_dims.prod()), 0);
  const int nx = hint_dims[0], ny = hint_dims[1], nz = hint_dims[2];
#pragma omp parallel for schedule(dynamic, 64)
  for (int c = 0; c < nx * ny * nz; ++c) {
    const int ix = c / (ny * nz), iy = (c / nz) % ny, iz = c % nz;
    hint_face[c] = nearest_face_growing(hint_min + hint_cell * Vec3d(ix + 0.5, iy + 0.5, iz + 0.5));
  }
}

double FieldCore::closest_distance(const float* p, float cap) const {
  const Vec3d q(p[0], p[1], p[2]);
  Eigen::Array3i cell = ((q - hint_min) / hint_cell).array().floor().cast<int>();
  cell = cell.max(0).min(hint_dims - 1);
  const unsigned f = hint_face[(static_cast<std::size_t>(cell[0]) * hint_dims[1] + cell[1]) * hint_dims[2] + cell[2]];
  const double bound = std::sqrt(point_triangle_distance2(q, vertex(f, 0), vertex(f, 1), vertex(f, 2)));
  // Slightly wider than the bound, so float rounding in Embree's culling cannot drop the face itself.
  const float radius = std::min(static_cast<float>(bound * (1.0 + 1e-6) + 1e-9), cap);
  PointQueryState state{this, q, std::numeric_limits<double>::infinity()};
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  RTCPointQuery query{p[0], p[1], p[2], 0.0f, radius};
  rtcPointQuery(scene, &query, &context, closest_point_callback, &state);
  return std::min(std::sqrt(state.best2), static_cast<double>(cap));
}

bool FieldCore::inside_parity(const float* p, const std::vector<Vec3d>& dirs, std::vector<RayHit>& hits) const {
  const int n = static_cast<int>(dirs.size());
  int inside_votes = 0, outside_votes = 0;
  for (int k = 0; k < n && 2 * inside_votes <= n && 2 * outside_votes <= n; ++k) {
    ParityContext rc;
    rtcInitIntersectContext(&rc.context);
    rc.context.filter = record_and_reject;
    rc.impl = this;
    rc.origin = Vec3d(p[0], p[1], p[2]);
    rc.dir = dirs[k];
    rc.hits = &hits;
    hits.clear();
    RTCRay ray{};
    ray.org_x = p[0], ray.org_y = p[1], ray.org_z = p[2];
    ray.dir_x = static_cast<float>(dirs[k].x()), ray.dir_y = static_cast<float>(dirs[k].y()), ray.dir_z = static_cast<float>(dirs[k].z());
    ray.tnear = 0.0f;
    ray.tfar = std::numeric_limits<float>::infinity();
    ray.mask = 0xFFFFFFFFu;
    rtcOccluded1(scene, &rc.context, &ray);
    (count_crossings(hits, hit_merge_eps) % 2 ? inside_votes : outside_votes) += 1;
  }
  return 2 * inside_votes > n;
}

// Generalised winding number (Jacobson et al. 2013): the solid angles of all faces seen from p,
// each by the formula of Van Oosterom and Strackee, summed over 4 pi. |w| > 1/2 is inside, whatever
// the global orientation.
bool FieldCore::inside_winding(const float* p) const {
  const Vec3d q(p[0], p[1], p[2]);
  double total = 0;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Vec3d a = vertex(f, 0) - q, b = vertex(f, 1) - q, c = vertex(f, 2) - q;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    total += 2.0 * std::atan2(num, den);
  }
  return std::abs(total / (4.0 * M_PI)) > 0.5;
}

}  // namespace

struct SignedDistanceField::Impl : FieldCore {};

SignedDistanceField::SignedDistanceField(TriangleMesh mesh) : impl_(std::make_unique<Impl>()) {
  impl_->topology = check_mesh(mesh);
  impl_->mesh = std::move(mesh);
  impl_->build();
}
SignedDistanceField::~SignedDistanceField() = default;
SignedDistanceField::SignedDistanceField(SignedDistanceField&&) noexcept = default;
SignedDistanceField& SignedDistanceField::operator=(SignedDistanceField&&) noexcept = default;

const TriangleMesh& SignedDistanceField::mesh() const { return impl_->mesh; }
const MeshTopology& SignedDistanceField::topology() const { return impl_->topology; }

namespace {

void check_points(const Eigen::Ref<const Points3f>& points, Eigen::Index out_size) {
  if (out_size != points.rows())
    throw std::invalid_argument("signed distance: output has " + std::to_string(out_size) + " entries for " +
                                std::to_string(points.rows()) + " points");
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    if (!points.row(i).allFinite()) throw std::invalid_argument("signed distance: query point " + std::to_string(i) + " is not finite");
}

void check_options(const SignedDistanceOptions& o, const MeshTopology& topo) {
  if (!(o.max_distance > 0)) throw std::invalid_argument("signed distance: max_distance must be > 0");
  if (o.inside_test == InsideTest::RayParity) {
    if (o.parity_rays < 1 || o.parity_rays % 2 == 0)
      throw std::invalid_argument("signed distance: parity_rays must be odd and >= 1, got " + std::to_string(o.parity_rays));
    if (!topo.closed())
      throw MeshError("mesh is open (" + std::to_string(topo.boundary_edges) + " boundary edges, " +
                      std::to_string(topo.misoriented_edges) +
                      " misoriented edges): ray-parity inside tests need a closed, consistently oriented mesh; "
                      "request winding-number signs (InsideTest::WindingNumber, inside_test=\"winding\") for open meshes");
  }
}

}  // namespace

void SignedDistanceField::distance(const Eigen::Ref<const Points3f>& points, Eigen::Ref<Eigen::VectorXf> out,
                                   float max_distance) const {
  check_points(points, out.size());
  if (!(max_distance > 0)) throw std::invalid_argument("distance: max_distance must be > 0");
  const Eigen::Index n = points.rows();
#pragma omp parallel for schedule(dynamic, 256)
  for (Eigen::Index i = 0; i < n; ++i) out[i] = static_cast<float>(impl_->closest_distance(points.data() + i * points.outerStride(), max_distance));
}

void SignedDistanceField::inside(const Eigen::Ref<const Points3f>& points,
                                 Eigen::Ref<Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>> out,
                                 const SignedDistanceOptions& options) const {
  check_points(points, out.size());
  check_options(options, impl_->topology);
  const Eigen::Index n = points.rows();
  const std::vector<Vec3d> dirs = parity_ray_directions(options.parity_rays);
  const bool winding = options.inside_test == InsideTest::WindingNumber;
#pragma omp parallel
  {
    std::vector<RayHit> hits;  // one per thread, reused for every ray
    hits.reserve(64);
#pragma omp for schedule(dynamic, 256)
    for (Eigen::Index i = 0; i < n; ++i)
      out[i] = winding ? impl_->inside_winding(points.data() + i * points.outerStride()) : impl_->inside_parity(points.data() + i * points.outerStride(), dirs, hits);
  }
}

void SignedDistanceField::signed_distance(const Eigen::Ref<const Points3f>& points, Eigen::Ref<Eigen::VectorXf> out,
                                          const SignedDistanceOptions& options) const {
  check_points(points, out.size());
  check_options(options, impl_->topology);
  const Eigen::Index n = points.rows();
  const std::vector<Vec3d> dirs = parity_ray_directions(options.parity_rays);
  const bool winding = options.inside_test == InsideTest::WindingNumber;
#pragma omp parallel
  {
    std::vector<RayHit> hits;
    hits.reserve(64);
#pragma omp for schedule(dynamic, 256)
    for (Eigen::Index i = 0; i < n; ++i) {
      const float* p = points.data() + i * points.outerStride();
      if (options.cap_outside_only) {  // sign first: inside points are searched without the cap
        const bool in = winding ? impl_->inside_winding(p) : impl_->inside_parity(p, dirs, hits);
        const float d = static_cast<float>(
            impl_->closest_distance(p, in ? std::numeric_limits<float>::infinity() : options.max_distance));
        out[i] = in && d > 0 ? -d : d;
        continue;
      }
      const float d = static_cast<float>(impl_->closest_distance(p, options.max_distance));
      const bool in = d > 0 && (winding ? impl_->inside_winding(p) : impl_->inside_parity(p, dirs, hits));
      out[i] = in ? -d : d;
    }
  }
}

}  // namespace unihm
