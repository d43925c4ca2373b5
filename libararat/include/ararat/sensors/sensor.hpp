#pragma once
/// \file
/// Sensors as one concept (docs/architecture.md, "Sensors and the render loop"). A sensor has
/// *streams*: independent estimates, each with its own random streams and its own tally — the
/// views of a brf sensor, the pixels of a camera, the one estimate of an albedo sensor. For
/// sample j of a run of n samples of stream k it makes the primary ray (and, for per-view maps,
/// the target point it went through) and says which wavelength stratum the sample takes. The
/// render loop (integrator/render.hpp) is the same for every sensor; what the estimates mean
/// (reflectance factors scaled by pi / E_total, or radiance) is the sensor's `radiance()`.
///
/// Stratified dimensions (RSR wavelengths, albedo directions, pixel jitter) are paired by an
/// independent keyed permutation of the stratum index per dimension (permute_index), never by
/// the sample index itself: stratum i of one dimension tied to stratum i of another integrates
/// along the diagonal instead of over the product, which biases any result whose spectral and
/// angular (or spatial) variations do not separate.
#include <cmath>
#include <concepts>
#include <cstdint>
#include <utility>
#include <vector>

#include "ararat/core/rng.hpp"
#include "ararat/core/sampling.hpp"
#include "ararat/sensors/brf_sensor.hpp"

namespace ararat {

/// Stream ids (RngStream's pixel key): views of a brf sensor use 0, 1, ..., the albedo sensor
/// kAlbedoStream, pixel p of a camera kCameraStream + p (all below 2^48).
inline constexpr std::uint64_t kAlbedoStream = 1ull << 40;
inline constexpr std::uint64_t kCameraStream = 2ull << 40;

/// One primary sample: the ray, and (brf sensor) the target point (u1, u2) in [0, 1)^2 it went
/// through, for the per-view maps; negative when the sensor has none.
struct PrimarySample {
    Ray ray;
    double u1 = -1, u2 = -1;
};

/// What the render loop asks of a sensor. `sample` draws from `rng`, the stream keyed by
/// (seed, stream_key(k), sample index, 0); j is the sample's index within its run of n (the
/// stratum index), so a run of n samples covers every stratum once.
template <class S>
concept Sensor = requires(const S& s, std::size_t k, std::uint64_t j, std::uint64_t n, RngStream& rng) {
    { s.streams() } -> std::convertible_to<std::size_t>;
    { s.stream_key(k) } -> std::convertible_to<std::uint64_t>;
    { s.sample(k, j, n, rng) } -> std::same_as<PrimarySample>;
    { s.light_stratum(k, j, n) } -> std::convertible_to<std::uint64_t>;
    { s.radiance() } -> std::convertible_to<bool>;
};

/// The brf sensor (docs/job.md `type = "brf"`): per view, orthographic rays through points drawn
/// uniformly over the target rectangle (uniform, unstratified positions keep the per-sample
/// variance an unbiased estimate of the error); the wavelength stratum is the sample index.
struct BrfSensor {
    std::vector<ViewDirection> views;
    TargetArea target;
    std::vector<Vec3d> to_sensor;  ///< per view, once (not per sample)

    BrfSensor(std::vector<ViewDirection> v, const TargetArea& t) : views(std::move(v)), target(t) {
        for (const auto& w : views) to_sensor.push_back(w.towards_sensor());
    }
    std::size_t streams() const { return views.size(); }
    std::uint64_t stream_key(std::size_t k) const { return std::uint64_t(k); }
    std::uint64_t light_stratum(std::size_t, std::uint64_t j, std::uint64_t) const { return j; }
    PrimarySample sample(std::size_t k, std::uint64_t, std::uint64_t, RngStream& rng) const {
        const double u1 = rng.next_double(), u2 = rng.next_double();
        return {brf_primary_ray(target, to_sensor[k], u1, u2), u1, u2};
    }
    bool radiance() const { return false; }
};

/// Directional-hemispherical reflectance (albedo): exitant directions cosine-distributed over
/// the hemisphere, stratified in (sin^2 theta, phi) (Lewis & Muller 1992, eq. 13) on a side x
/// side grid (the leftovers random), positions uniform over the target. The mean of pi L /
/// E_total over such rays is the albedo. The wavelength strata are paired with the direction
/// strata by a keyed permutation. Stratification makes the reported standard error
/// conservative.
struct AlbedoSensor {
    TargetArea target;
    std::uint64_t wl_key;  ///< the permutation key of the wavelength strata, once

    AlbedoSensor(const TargetArea& t, std::uint64_t seed) : target(t), wl_key(mix64(seed ^ kAlbedoStream)) {}
    std::size_t streams() const { return 1; }
    std::uint64_t stream_key(std::size_t) const { return kAlbedoStream; }
    std::uint64_t light_stratum(std::size_t, std::uint64_t j, std::uint64_t n) const {
        return permute_index(j, n, wl_key);
    }
    PrimarySample sample(std::size_t, std::uint64_t j, std::uint64_t n, RngStream& rng) const {
        const std::uint64_t side = std::max<std::uint64_t>(1, std::uint64_t(std::sqrt(double(n))));
        double s1 = rng.next_double(), s2 = rng.next_double();
        if (j < side * side) {
            s1 = (double(j / side) + s1) / double(side);
            s2 = (double(j % side) + s2) / double(side);
        }
        const Vec3d local = sample_cosine_hemisphere<double>(s1, s2);
        const double u1 = rng.next_double(), u2 = rng.next_double();
        return {brf_primary_ray(target, local, u1, u2)};
    }
    bool radiance() const { return false; }
};

/// A pinhole camera's pixels (docs/job.md `type = "perspective"`): per pixel, samples on a
/// jittered grid of side x side cells (the leftovers random), the wavelength strata paired with
/// the cells by a keyed permutation per pixel. Pixels are row-major, top row first. Radiance.
struct CameraSensor {
    PerspectiveCamera camera;
    std::uint64_t seed = 0;

    std::size_t streams() const { return std::size_t(camera.width) * std::size_t(camera.height); }
    std::uint64_t stream_key(std::size_t p) const { return kCameraStream + p; }
    std::uint64_t light_stratum(std::size_t p, std::uint64_t j, std::uint64_t n) const {
        return permute_index(j, n, mix64(seed ^ (kCameraStream + p)));
    }
    PrimarySample sample(std::size_t p, std::uint64_t j, std::uint64_t n, RngStream& rng) const {
        const std::uint64_t side = std::max<std::uint64_t>(1, std::uint64_t(std::sqrt(double(n))));
        double j1 = rng.next_double(), j2 = rng.next_double();
        if (j < side * side) {
            j1 = (double(j % side) + j1) / double(side);
            j2 = (double(j / side) + j2) / double(side);
        }
        const std::size_t x = p % std::size_t(camera.width), y = p / std::size_t(camera.width);
        return {camera.ray(double(x) + j1, double(y) + j2)};
    }
    bool radiance() const { return true; }
};

static_assert(Sensor<BrfSensor> && Sensor<AlbedoSensor> && Sensor<CameraSensor>);

}  // namespace ararat
