// Material maps end to end (docs/scene-format.md, "matmap"): transparent texels are cut-outs for
// camera rays and shadow rays alike, on facets with `!local` (u,v) and on discs. Known answers:
// the shadow of a leaf-shaped cut-out (the legacy HIPL mask BPS1_C.hips) has exactly its opaque
// area, computed here from the image; a canopy of half-transparent discs has the gap fraction of
// a canopy of half the leaf area (Boolean model, Beer's law).
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/image/hipl.hpp"
#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"
#include "catch.hpp"
#include "render_util.hpp"

using namespace ararat;
using ararat::test::DiscCanopy;
using ararat::test::Scratch;

namespace {

const std::string kMask = std::string(ARARAT_SOURCE_DIR) + "/data/legacy/hipl/BPS1_C.hips";

/// A square facet [x0, x0 + 1] x [y0, y0 + 1] at height z with !local (u,v) = (x - x0, y - y0),
/// over a ground plane; a periodic 2 x 2 m tile.
std::string leaf_square(double x0, double y0, double z) {
    std::ostringstream o;
    o.precision(17);
    o << "v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\nusemtl cutout\n";
    const double c[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (const auto& q : c) o << "v " << x0 + q[0] << ' ' << y0 + q[1] << ' ' << z << "\n!local -1 " << q[0] << ' ' << q[1] << "\n";
    o << "f -4 -3 -2\nf -4 -2 -1\n";
    return o.str();
}

const char* kSquareJob = R"([scene]
objects = "scene.obj"
materials = "m.matlib"
periodic = true
tile = [0, 0, 2, 2]
[spectral]
bands_nm = [650]
[sun]
zenith_deg = 0.0
[sensor]
type = "brf"
view_zenith_deg = [0]
view_azimuth_deg = [0]
target = [0, 0, 2, 2]
[sampling]
rays_per_view = 200000
max_order = 1
)";

/// A rows x cols image of one value per texel (row-major), written as HIPL: `format` bytes or floats.
void write_map(const Scratch& s, const std::string& name, int rows, int cols, std::vector<double> values,
               int format = image::kHiplByte) {
    image::HiplImage im;
    im.rows = rows;
    im.cols = cols;
    im.pixel_format = format;
    im.values = std::move(values);
    image::write_hipl((s.dir / name).string(), im);
}

/// Opaque (DN 0) texels of the mask, row-major (row = v, column = u).
std::vector<char> opaque_texels(int& rows, int& cols) {
    const image::HiplImage m = image::read_hipl(kMask);
    rows = m.rows;
    cols = m.cols;
    std::vector<char> o(m.values.size());
    for (std::size_t i = 0; i < o.size(); ++i) o[i] = m.values[i] == 0.0;
    return o;
}

}  // namespace

TEST_CASE("matmap: a leaf-shaped cut-out shadows exactly its opaque area (sun and view at nadir)", "[render][maps]") {
    int rows = 0, cols = 0;
    const std::vector<char> leaf = opaque_texels(rows, cols);
    REQUIRE(rows == 512);
    REQUIRE(cols == 512);
    const double f = double(std::count(leaf.begin(), leaf.end(), 1)) / double(leaf.size());
    REQUIRE(f > 0.3);
    REQUIRE(f < 0.5);
    Scratch s;
    s.write("leaf.matmap", "material_map: " + kMask + "\nattributes:\n0 leaf\n255 TRANSPARENT\n");
    s.write("m.matlib", "srm soil 1\nsrm leaf 0\nmatmap cutout leaf.matmap\n");
    s.write("scene.obj", leaf_square(0.5, 0.5, 0.5));
    const auto r = s.run(kSquareJob);
    // black leaf, white soil, sun = view: the lit and seen ground is the tile minus the leaf
    const double expect = 1.0 - f * 1.0 / 4.0;
    const double brf = r.views[0].brf.value[0], se = r.views[0].brf.stderr[0];
    INFO("brf " << brf << " +- " << se << " expected " << expect << " (opaque fraction " << f << ")");
    CHECK(se > 0);
    CHECK(se < 1e-3);
    CHECK(std::abs(brf - expect) < 4 * se);
    // an opaque square (no map) shadows all of it: the map is what makes the difference
    s.write("m.matlib", "srm soil 1\nsrm leaf 0\nsrm cutout 0\n");
    const auto solid = s.run(kSquareJob);
    CHECK(std::abs(solid.views[0].brf.value[0] - 0.75) < 4 * solid.views[0].brf.stderr[0] + 1e-9);
}

TEST_CASE("matmap: shadow rays see the same cut-outs (oblique sun: leaf and displaced shadow)", "[render][maps]") {
    int rows = 0, cols = 0;
    const std::vector<char> leaf = opaque_texels(rows, cols);
    // Sun at 30 degrees: the shadow of a facet at height h = 0.5 / tan 30 falls 0.5 m = 256
    // texels away along the sun's horizontal direction; the nadir view sees the ground outside
    // leaf ∪ shadow. The direction is taken from the renderer's own convention (the job's
    // azimuth through direction_from_angles), so only the cut-out logic is under test.
    const double sza = 30.0;
    for (double saz : {0.0, 90.0}) {
        const Vec3d sun = direction_from_angles(radians(sza), radians(saz));
        const double h = 0.5 / std::tan(radians(sza));
        const double sx = -h * sun.x / sun.z, sy = -h * sun.y / sun.z;  // shadow offset on the ground
        const int dj = int(std::lround(sx * cols)), di = int(std::lround(sy * rows));
        REQUIRE(std::abs(std::abs(dj) + std::abs(di) - 256) == 0);
        // union of the leaf and its shadow on a texel grid of the tile (1024 x 1024)
        const int n = 2 * cols;
        std::vector<char> dark(std::size_t(n) * std::size_t(n), 0);
        auto mark = [&](int i, int j) {
            i = ((i % n) + n) % n;
            j = ((j % n) + n) % n;
            dark[std::size_t(i) * std::size_t(n) + std::size_t(j)] = 1;
        };
        for (int i = 0; i < rows; ++i)
            for (int j = 0; j < cols; ++j)
                if (leaf[std::size_t(i) * std::size_t(cols) + std::size_t(j)]) {
                    mark(i + rows / 2, j + cols / 2);            // the leaf over [0.5, 1.5]^2
                    mark(i + rows / 2 + di, j + cols / 2 + dj);  // its shadow
                }
        const double dark_fraction = double(std::count(dark.begin(), dark.end(), 1)) / double(dark.size());
        // what shadow rays blind to the cut-outs would give: the leaf plus a whole-square shadow
        std::vector<char> wrong = dark;
        for (int i = 0; i < rows; ++i)
            for (int j = 0; j < cols; ++j) {
                const int a = i + rows / 2 + di, b = j + cols / 2 + dj;
                wrong[std::size_t(((a % n) + n) % n) * std::size_t(n) + std::size_t(((b % n) + n) % n)] = 1;
            }
        const double wrong_fraction = double(std::count(wrong.begin(), wrong.end(), 1)) / double(wrong.size());
        Scratch s;
        s.write("leaf.matmap", "material_map: " + kMask + "\nattributes:\n0 leaf\n255 TRANSPARENT\n");
        s.write("m.matlib", "srm soil 1\nsrm leaf 0\nmatmap cutout leaf.matmap\n");
        s.write("scene.obj", leaf_square(0.5, 0.5, h));
        std::ostringstream sun_set;
        sun_set << "sun.azimuth_deg=" << saz;
        const auto r = s.run(kSquareJob, {"sun.zenith_deg=30", sun_set.str()});
        const double brf = r.views[0].brf.value[0], se = r.views[0].brf.stderr[0];
        // BRF of a white Lambertian ground = 1 where lit: the lit, seen fraction of the tile
        const double expect = 1.0 - dark_fraction;
        INFO("sun azimuth " << saz << " brf " << brf << " +- " << se << " expected " << expect << " (shadow offset "
                            << dj << ", " << di << " texels; blind shadow rays would give " << 1.0 - wrong_fraction
                            << ")");
        CHECK(std::abs(brf - expect) < 4 * se);
        CHECK(std::abs(wrong_fraction - dark_fraction) > 20 * se);  // the test can tell the two apart
    }
}

TEST_CASE("matmap: a canopy of half-transparent discs has the gap fraction of half the leaf area", "[render][maps]") {
    // Disc (u,v) span the disc's square; a 1 x 2 map makes the half v < 1/2 a leaf and the other
    // half a cut-out: exactly half of every disc is opaque. Black leaves over a white soil, at the
    // hot spot (sun = view): BRF = the gap probability along the sun, exp(-G L_opaque / mu) for a
    // Boolean model of small leaves (G = 1/2, spherical normals). The same canopy with whole discs
    // and half the discs has the same answer; both are checked against Beer's law and each other.
    Scratch s;
    write_map(s, "half.hips", 2, 1, {0, 255});
    s.write("half.matmap", "material_map: half.hips\nattributes:\n0 black\n255 TRANSPARENT\n");
    s.write("m.matlib", "srm soil 1\nsrm black 0\nmatmap leaf half.matmap\n");
    const char* job = R"([scene]
objects = "scene.obj"
materials = "m.matlib"
[spectral]
bands_nm = [650]
[sun]
zenith_deg = 30.0
azimuth_deg = 20.0
[sensor]
type = "brf"
view_zenith_deg = [30]
view_azimuth_deg = [20]
[sampling]
rays_per_view = 100000
max_order = 1
)";
    const double mu = std::cos(radians(30.0));
    struct Case { int n; bool cut; } cases[2] = {{8000, true}, {4000, false}};
    double brf[2], se[2], sd_real[2];
    for (int k = 0; k < 2; ++k) {
        DiscCanopy c;
        c.n = cases[k].n;
        c.w = 12;
        c.r = 0.1;
        c.seed = 11 + std::uint64_t(k);
        std::string obj = c.obj();
        if (!cases[k].cut) obj.replace(obj.find("usemtl leaf"), 11, "usemtl black");
        s.write("scene.obj", obj);
        const auto r = s.run(job, c.periodic_sets());
        brf[k] = r.views[0].brf.value[0];
        se[k] = r.views[0].brf.stderr[0];
        const double opaque = (cases[k].cut ? 0.5 : 1.0) * kPi * c.r * c.r;
        const double lai = c.n * opaque / (c.w * c.w);
        const double p0 = std::exp(-0.5 * lai / mu);
        // realization noise of a Boolean model's gap fraction over the tile (test_canopy.cpp)
        sd_real[k] = p0 * std::sqrt(0.5 * lai / mu * opaque * 0.5 / mu / (c.w * c.w));
        INFO("case " << k << " brf " << brf[k] << " +- " << se[k] << " Beer " << p0 << " realization sd "
                     << sd_real[k]);
        CHECK(std::abs(brf[k] - p0) < 4 * std::sqrt(se[k] * se[k] + sd_real[k] * sd_real[k]));
    }
    const double sd = std::sqrt(se[0] * se[0] + se[1] * se[1] + sd_real[0] * sd_real[0] + sd_real[1] * sd_real[1]);
    INFO("cut-out " << brf[0] << " whole half-density " << brf[1] << " sd " << sd);
    CHECK(std::abs(brf[0] - brf[1]) < 4 * sd);
    // Beer's law at the full disc area would be far off: the cut-outs matter
    const double full = std::exp(-0.5 * (8000 * kPi * 0.01 / 144.0) / mu);
    CHECK(std::abs(brf[0] - full) > 10 * sd);
}

namespace {

/// A 1 x 1 m facet at z = 0 with !local (u,v) = (x, y) of material `bumped`, nothing else.
const char* kFacet = "usemtl bumped\nv 0 0 0\n!local -1 0 0\nv 1 0 0\n!local -1 1 0\nv 1 1 0\n!local -1 1 1\n"
                     "v 0 1 0\n!local -1 0 1\nf -4 -3 -2\nf -4 -2 -1\n";

const char* kFacetJob = R"([scene]
objects = "scene.obj"
materials = "m.matlib"
[spectral]
bands_nm = [650]
[sun]
zenith_deg = 30.0
[sensor]
type = "brf"
view_zenith_deg = [0, 40]
view_azimuth_deg = [0]
target = [0.1, 0.1, 0.9, 0.9]
[sampling]
rays_per_view = 4000
max_order = 1
)";

}  // namespace

TEST_CASE("bump: a height ramp tilts the shading normal by its slope (Lambertian facet, point sun)", "[render][maps]") {
    // h(u) = H j at texel centre j of a 64 x 1 image: slope dh/dx = 64 H on a 1 m facet whose u
    // runs along x, i.e. the displaced surface z = s x with normal (-s, 0, 1)/|.|. Away from the
    // edge texels (the target keeps to [0.1, 0.9]^2) a Lambertian surface of reflectance rho
    // then has BRF = rho (ws . n') / cos(theta_s) for every view: exactly, per hit.
    Scratch s;
    const double slope = std::tan(radians(20.0));
    std::vector<double> ramp;
    for (int j = 0; j < 64; ++j) ramp.push_back(j);
    write_map(s, "ramp.hips", 1, 64, ramp, image::kHiplFloat);
    std::ostringstream lib;
    lib.precision(17);
    lib << "srm paint 0.5\nbump bumped ramp.hips u material=paint height=" << slope / 64 << "\n";
    s.write("m.matlib", lib.str());
    s.write("scene.obj", kFacet);
    const Vec3d np = normalize(Vec3d{-slope, 0, 1});
    double spread = 0;
    for (double saz : {0.0, 90.0, 180.0, 270.0}) {
        std::ostringstream az;
        az << "sun.azimuth_deg=" << saz;
        const auto r = s.run(kFacetJob, {az.str()});
        const Vec3d ws = direction_from_angles(radians(30.0), radians(saz));
        const double expect = 0.5 * std::max(0.0, dot(ws, np)) / ws.z;
        for (const auto& v : r.views) {
            INFO("sun azimuth " << saz << " view zenith " << v.zenith_deg << " brf " << v.brf.value[0] << " +- "
                                << v.brf.stderr[0] << " expected " << expect);
            CHECK(std::abs(v.brf.value[0] - expect) < 2e-5 + 4 * v.brf.stderr[0]);
        }
        spread = std::max(spread, std::abs(expect - 0.5));
    }
    // the same facet without the bump has BRF = rho: the ramp is what moves it
    CHECK(spread > 0.05);
    // mode v: a ramp along u changes nothing
    lib.str("");
    lib << "srm paint 0.5\nbump bumped ramp.hips v material=paint height=" << slope / 64 << "\n";
    s.write("m.matlib", lib.str());
    const auto flat = s.run(kFacetJob);
    for (const auto& v : flat.views) CHECK(std::abs(v.brf.value[0] - 0.5) < 2e-5);
}

TEST_CASE("bump: a rough white surface under an isotropic sky never creates energy", "[render][maps]") {
    // White Lambertian facet tiled periodically (so light meets the surface only once), random
    // heights: HDRF <= 1 for every view (a shading normal can lose energy, never create it), and
    // close to 1 (the loss is bounded by the directions whose shading and geometric sides differ).
    Scratch s;
    std::vector<double> rough;
    RngStream rng(3, 0, 0, 0);
    for (int i = 0; i < 32 * 32; ++i) rough.push_back(rng.next_double());
    write_map(s, "rough.hips", 32, 32, rough, image::kHiplFloat);
    s.write("m.matlib", "srm white 1\nbump bumped rough.hips material=white height=0.01\n");
    s.write("scene.obj", kFacet);
    const auto r = s.run(kFacetJob, {"scene.periodic=true", "scene.tile=[0, 0, 1, 1]", "sensor.target=[0, 0, 1, 1]",
                                     "sun.irradiance=0", "sky.radiance=1", "sampling.rays_per_view=40000",
                                     "sampling.max_order=0", "sensor.view_zenith_deg=[0, 40, 70]"});
    for (const auto& v : r.views) {
        INFO("view zenith " << v.zenith_deg << " hdrf " << v.brf.value[0] << " +- " << v.brf.stderr[0]);
        CHECK(v.brf.value[0] <= 1.0 + 3 * v.brf.stderr[0]);
        CHECK(v.brf.value[0] > 0.8);
    }
}

TEST_CASE("matmap: the (u,v) of every primitive type reach the map (half cut-outs seen from above)", "[render][maps]") {
    // A 2 x 1 map: u < 1/2 black, u >= 1/2 transparent (v split for the horizontal cylinder, whose
    // u runs round its axis). Black objects over a white ground, sun and view at nadir: BRF over
    // the unit square = 1 - (opaque area projected on the ground), known for each shape.
    Scratch s;
    write_map(s, "u.hips", 1, 2, {0, 255});
    write_map(s, "v.hips", 2, 1, {0, 255});
    s.write("u.matmap", "material_map: u.hips\nattributes:\n0 black\n255 TRANSPARENT\n");
    s.write("v.matmap", "material_map: v.hips\nattributes:\n0 black\n255 TRANSPARENT\n");
    s.write("m.matlib", "srm soil 1\nsrm black 0\nmatmap half_u u.matmap\nmatmap half_v v.matmap\n");
    const std::string ground = "v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n";
    struct Shape { const char* name; std::string obj; double opaque; };
    const Shape shapes[] = {
        {"facet (!local)", "usemtl half_u\nv 0 0 0.5\n!local -1 0 0\nv 1 0 0.5\n!local -1 1 0\nv 1 1 0.5\n!local -1 1 1\n"
                           "v 0 1 0.5\n!local -1 0 1\nf -4 -3 -2\nf -4 -2 -1\n", 0.5},
        {"disc", "usemtl half_u\nv 0.5 0.5 0.5\nv 0 0 1\ndisc -2 -1 0.4\n", kPi * 0.16 / 2},
        {"sphere", "usemtl half_u\nv 0.5 0.5 0.5\nsph -1 0.4\n", kPi * 0.16 / 2},
        {"ellipsoid", "usemtl half_u\nv 0.5 0.5 0.3\nell -1 0.4 0.3 0.2\n", kPi * 0.4 * 0.3 / 2},
        {"spheroid", "usemtl half_u\nv 0.5 0.5 0.2\nv 0.5 0.5 0.8\nspheroid -2 -1 0.3\n", kPi * 0.09 / 2},
        {"cylinder", "usemtl half_v\nv 0.1 0.5 0.5\nv 0.9 0.5 0.5\ncyl -2 -1 0.2\n", 0.4 * 0.8 / 2},
        {"plane", "usemtl half_u\nv 0 0 1\nv 0 0 1\nplane -2 -1\n", 0.5},
    };
    const char* job = R"([scene]
objects = "scene.obj"
materials = "m.matlib"
[spectral]
bands_nm = [650]
[sun]
zenith_deg = 0.0
[sensor]
type = "brf"
view_zenith_deg = [0]
view_azimuth_deg = [0]
target = [0, 0, 1, 1]
reference_z = 0
[sampling]
rays_per_view = 100000
max_order = 1
)";
    for (const Shape& sh : shapes) {
        s.write("scene.obj", ground + sh.obj);
        const auto r = s.run(job);
        const double brf = r.views[0].brf.value[0], se = r.views[0].brf.stderr[0];
        INFO(sh.name << ": brf " << brf << " +- " << se << " expected " << 1 - sh.opaque);
        CHECK(se > 0);
        CHECK(std::abs(brf - (1 - sh.opaque)) < 4 * se);
    }
}

TEST_CASE("HIPL: a two-frame HIPL sky map lights the scene, one frame per band", "[render][hipl]") {
    // A uniform sky of radiance L_b per frame b over a white ground: the total irradiance is
    // E cos(theta_s) + pi L_b and the (sky-only) HDRF of the white ground is 1 per band.
    Scratch s;
    image::HiplImage sky;
    sky.frames = 2;
    sky.rows = 9;
    sky.cols = 36;
    sky.pixel_format = image::kHiplFloat;
    for (int f = 0; f < 2; ++f)
        for (int p = 0; p < 9 * 36; ++p) sky.values.push_back(f == 0 ? 0.1 : 0.2);
    image::write_hipl((s.dir / "sky.hips").string(), sky, image::ByteOrder::little);
    s.write("m.matlib", "srm soil 1\n");
    s.write("scene.obj", "v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n");
    const char* job = R"([scene]
objects = "scene.obj"
materials = "m.matlib"
[spectral]
bands_nm = [650, 860]
[sun]
zenith_deg = 30.0
irradiance = 0
[sky]
radiance = "sky.hips"
[sensor]
type = "brf"
view_zenith_deg = [0, 50]
view_azimuth_deg = [0]
target = [-1, -1, 1, 1]
[sampling]
rays_per_view = 4000
)";
    const auto r = s.run(job);
    REQUIRE(r.e_total.size() == 2);
    CHECK(r.e_total[0] == Approx(kPi * 0.1).epsilon(1e-4));
    CHECK(r.e_total[1] == Approx(kPi * 0.2).epsilon(1e-4));
    for (const auto& v : r.views)
        for (std::size_t b = 0; b < 2; ++b) CHECK(std::abs(v.brf.value[b] - 1.0) < 1e-4 + 4 * v.brf.stderr[b]);
}
