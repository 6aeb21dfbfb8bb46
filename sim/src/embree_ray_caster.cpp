#include "multilevel_mapping/sim/ray_caster.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mlm::sim {
namespace {

constexpr double kMinRange = 1e-9;
constexpr std::size_t kPacket = 16;

// An intersect context that carries the accepted-triangle mask to the context filter.
struct AcceptContext {
  RTCIntersectContext context;  // first member, so Embree's pointer is a pointer to this
  const std::uint8_t* accepted = nullptr;
};

void rejectUnaccepted(const RTCFilterFunctionNArguments* args) {
  const auto* accept = reinterpret_cast<const AcceptContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    if (accept->accepted[RTCHitN_primID(args->hit, args->N, i)] == 0) args->valid[i] = 0;
  }
}

// Embree keeps hits at t <= tfar; one float step beyond the limit loses no hit to rounding,
// and the refined range is checked against the limit in double.
float farLimit(double max_range_m) {
  const auto limit = static_cast<float>(max_range_m);
  return std::nextafter(limit, std::numeric_limits<float>::infinity());
}

RTCRayHit makeRayHit(const Vector3& origin, const Vector3& direction, float tfar) {
  RTCRayHit rh{};
  rh.ray.org_x = static_cast<float>(origin.x());
  rh.ray.org_y = static_cast<float>(origin.y());
  rh.ray.org_z = static_cast<float>(origin.z());
  rh.ray.dir_x = static_cast<float>(direction.x());
  rh.ray.dir_y = static_cast<float>(direction.y());
  rh.ray.dir_z = static_cast<float>(direction.z());
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = tfar;
  rh.ray.mask = std::numeric_limits<unsigned>::max();
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

[[noreturn]] void fail(RTCDevice device, const std::string& what) {
  throw std::runtime_error("EmbreeRayCaster: " + what + " failed (error " +
                           std::to_string(static_cast<int>(rtcGetDeviceError(device))) + ")");
}

}  // namespace

struct EmbreeRayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }
};

EmbreeRayCaster::EmbreeRayCaster(std::vector<Triangle> triangles)
    : RayCaster(std::move(triangles)), impl_(std::make_unique<Impl>()) {
  // The worlds are small: building on the calling thread beats waking a thread pool.
  impl_->device = rtcNewDevice("threads=1");
  if (impl_->device == nullptr) fail(nullptr, "rtcNewDevice");
  impl_->scene = rtcNewScene(impl_->device);
  // Robust: no leaks through shared edges (a robot must never fall through a floor) for ~6 %
  // more time per ray; the context filter carries castAccepting's mask.
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  const std::size_t count = this->triangles().size();
  if (count > 0) {
    RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * count));
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), count));
    if (vertices == nullptr || indices == nullptr) fail(impl_->device, "rtcSetNewGeometryBuffer");
    for (std::size_t i = 0; i < count; ++i) {
      const Triangle& t = this->triangles()[i];
      const Vector3* corners[3] = {&t.a, &t.b, &t.c};
      for (std::size_t k = 0; k < 3; ++k) {
        for (int axis = 0; axis < 3; ++axis) {
          vertices[9 * i + 3 * k + axis] = static_cast<float>((*corners[k])[axis]);
        }
        indices[3 * i + k] = static_cast<unsigned>(3 * i + k);
      }
    }
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(impl_->scene, geometry);  // primID = triangle index
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(impl_->scene);
  if (rtcGetDeviceError(impl_->device) != RTC_ERROR_NONE) fail(impl_->device, "building the scene");
}

EmbreeRayCaster::~EmbreeRayCaster() = default;

std::optional<RayHit> EmbreeRayCaster::refine(const Vector3& origin,
                                              const Vector3& unit_direction, double max_range_m,
                                              float range_m, std::uint32_t index) const {
  // Against the plane of Embree's triangle in double: exact up to rounding, where Embree's
  // float range is off by ~1e-6 of the coordinates.
  const Vector3& n = normal(index);
  const double n_dot_d = n.dot(unit_direction);
  double t = range_m;
  if (std::abs(n_dot_d) > 1e-12) t = n.dot(triangles()[index].a - origin) / n_dot_d;
  if (!(t > kMinRange && t <= max_range_m)) return std::nullopt;
  return makeHit(origin, unit_direction, t, index);
}

std::optional<RayHit> EmbreeRayCaster::cast(const Vector3& origin, const Vector3& unit_direction,
                                            double max_range_m) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh = makeRayHit(origin, unit_direction, farLimit(max_range_m));
  rtcIntersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return refine(origin, unit_direction, max_range_m, rh.ray.tfar, rh.hit.primID);
}

std::optional<RayHit> EmbreeRayCaster::castAccepting(
    const Vector3& origin, const Vector3& unit_direction, double max_range_m,
    const std::vector<std::uint8_t>& accepted) const {
  AcceptContext accept;
  rtcInitIntersectContext(&accept.context);
  accept.context.filter = rejectUnaccepted;
  accept.accepted = accepted.data();
  RTCRayHit rh = makeRayHit(origin, unit_direction, farLimit(max_range_m));
  rtcIntersect1(impl_->scene, &accept.context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return refine(origin, unit_direction, max_range_m, rh.ray.tfar, rh.hit.primID);
}

void EmbreeRayCaster::castMany(const Vector3* origins, const Vector3* unit_directions,
                               std::size_t count, double max_range_m,
                               std::optional<RayHit>* hits) const {
  // Packets of 16 coherent rays: measured on the VLP-16 scan of the default world at 2.7 ms
  // against 3.2 ms for streams (rtcIntersect1M, 64 to 1024 rays per call) and 4.5 ms for one
  // rtcIntersect1 per ray.
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  const float tfar = farLimit(max_range_m);
  for (std::size_t first = 0; first < count; first += kPacket) {
    const std::size_t n = std::min(kPacket, count - first);
    alignas(64) int valid[kPacket];
    alignas(64) RTCRayHit16 packet;
    for (std::size_t k = 0; k < kPacket; ++k) {
      valid[k] = k < n ? -1 : 0;
      const std::size_t i = first + (k < n ? k : 0);
      const RTCRayHit one = makeRayHit(origins[i], unit_directions[i], tfar);
      packet.ray.org_x[k] = one.ray.org_x;
      packet.ray.org_y[k] = one.ray.org_y;
      packet.ray.org_z[k] = one.ray.org_z;
      packet.ray.dir_x[k] = one.ray.dir_x;
      packet.ray.dir_y[k] = one.ray.dir_y;
      packet.ray.dir_z[k] = one.ray.dir_z;
      packet.ray.tnear[k] = one.ray.tnear;
      packet.ray.tfar[k] = one.ray.tfar;
      packet.ray.time[k] = 0.0f;
      packet.ray.mask[k] = one.ray.mask;
      packet.ray.id[k] = 0;
      packet.ray.flags[k] = 0;
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, impl_->scene, &context, &packet);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = first + k;
      hits[i] = packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID
                    ? std::nullopt
                    : refine(origins[i], unit_directions[i], max_range_m, packet.ray.tfar[k],
                             packet.hit.primID[k]);
    }
  }
}

}  // namespace mlm::sim
