// Physical identities checked end to end through run_job (docs/validation.md, identities):
// the sky shines only from above, ground is data, independent strata, honest per-pixel errors,
// the transparent-crossing rule, reciprocity, periodicity and translation invariance, and the
// closure of the tallies. Each compares two runs of one physical situation (or a run with an
// exact answer) within k reported standard errors.
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"
#include "catch.hpp"
#include "render_util.hpp"

using namespace ararat;
using ararat::test::DiscCanopy;
using ararat::test::Scratch;
using ararat::test::z_score;

namespace {

const char* kJob = R"([scene]
objects = "scene.obj"
materials = "m.matlib"
[spectral]
bands_nm = [650, 860]
[sun]
zenith_deg = 30.0
azimuth_deg = 0.0
[sensor]
type = "brf"
view_zenith_deg = [0, 50]
view_azimuth_deg = [120]
[sampling]
rays_per_view = 20000
)";

/// text without its first occurrence of part.
std::string without(std::string text, const std::string& part) {
    const auto at = text.find(part);
    if (at != std::string::npos) text.erase(at, part.size());
    return text;
}
const char* kViewKeys = "view_zenith_deg = [0, 50]\nview_azimuth_deg = [120]\n";

bool has_warning(const io::RunResult& r, const std::string& text) {
    for (const auto& w : r.warnings)
        if (w.find(text) != std::string::npos) return true;
    return false;
}

}  // namespace

TEST_CASE("identity: no ground = black ground under an isotropic sky (sky only from above)", "[render]") {
    // The same periodic canopy over a black soil and with no soil at all: a ray leaving
    // downwards sees no sky, exactly as a ray absorbed by a black soil. With the sky also
    // shining from below, the canopy without ground came out ~5x brighter.
    Scratch s;
    s.write("leaf.dat", "400 0.45 0.45\n900 0.45 0.45\n");
    s.write("m.matlib", "srm soil 0\nsrm leaf leaf.dat\n");
    DiscCanopy c;
    s.write("scene.obj", c.obj());
    DiscCanopy bare = c;
    bare.with_ground = false;
    s.write("bare.obj", bare.obj());
    std::vector<std::string> sets = c.periodic_sets();
    sets.insert(sets.end(), {"sun.irradiance=0", "sky.radiance=1.0"});
    const auto black = s.run(kJob, sets);
    sets.push_back("scene.objects=\"bare.obj\"");
    sets.push_back("sensor.reference_z=0");
    const auto none = s.run(kJob, sets);
    for (std::size_t v = 0; v < black.views.size(); ++v)
        for (std::size_t b = 0; b < 2; ++b) {
            const double a = black.views[v].brf.value[b], n = none.views[v].brf.value[b];
            INFO("view " << v << " band " << b << " black ground " << a << " no ground " << n);
            CHECK(a > 0.02);
            CHECK(std::abs(a - n) <= 1e-6 * a);  // the same paths: equal up to float rounding
        }
}

TEST_CASE("identity: a soil that transmits adds nothing from below: HDRF = rho", "[render]") {
    Scratch s;
    s.write("soil.dat", "400 0.2 0.3\n900 0.2 0.3\n");
    s.write("m.matlib", "srm soil soil.dat\n");
    s.write("scene.obj", "v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n");
    const auto r = s.run(kJob, {"sun.irradiance=0", "sky.radiance=1.0", "sensor.target=[-1, -1, 1, 1]"});
    CHECK(r.quantity == "hdrf");
    for (const auto& v : r.views) {
        INFO("hdrf " << v.brf.value[0] << " +- " << v.brf.stderr[0]);
        CHECK(v.brf.stderr[0] > 0);
        CHECK(std::abs(v.brf.value[0] - 0.2) < 4 * v.brf.stderr[0]);  // rho + tau = 0.5 if lit from below
    }
}

TEST_CASE("identity: a meshed soil marked as ground gives single_uncollided = brf = rho", "[render]") {
    Scratch s;
    s.write("m.matlib", "srm soil 0.35\n");
    s.write("scene.obj", "usemtl soil\nv -5 -5 0\nv 5 -5 0\nv 5 5 0\nv -5 5 0\nf 1 2 3\nf 1 3 4\n");
    const std::vector<std::string> target{"sensor.target=[-2, -2, 2, 2]"};
    std::vector<std::string> marked = target;
    marked.push_back("scene.ground_materials=[\"soil\"]");
    const auto r = s.run(kJob, marked);
    for (const auto& v : r.views) {
        CHECK(v.brf.value[0] == Approx(0.35).epsilon(1e-6));
        CHECK(v.single_uncollided.value[0] == v.brf.value[0]);
        CHECK(v.single_collided.value[0] == 0.0);
    }
    CHECK(r.geometry.ground == std::vector<std::string>{"material soil"});
    // unmarked, a mesh is not ground: its light is "collided" (documented default)
    const auto u = s.run(kJob, target);
    CHECK(u.views[0].single_uncollided.value[0] == 0.0);
    CHECK(u.views[0].single_collided.value[0] == Approx(0.35).epsilon(1e-6));
    // the same marking in the material library (`ground NAME`)
    s.write("m.matlib", "srm soil 0.35\nground soil\n");
    const auto g = s.run(kJob, target);
    CHECK(g.views[0].single_uncollided.value[0] == g.views[0].brf.value[0]);
    CHECK(g.views[0].brf.value[0] == Approx(0.35).epsilon(1e-6));
    CHECK(g.geometry.ground == std::vector<std::string>{"material soil"});
    // a name that is not a material of the scene is an error naming it
    CHECK_THROWS_WITH(s.run(kJob, {"scene.ground_materials=\"soyl\""}), Catch::Contains("no material 'soyl'"));
}

TEST_CASE("identity: RSR albedo of a red-edge canopy = impulse albedo at the RSR-mean reflectance", "[render]") {
    // At max_order 1 the albedo is linear in the leaf's rho and tau at each wavelength, so with
    // a box RSR the band albedo equals the albedo of constant leaves with the RSR-mean rho and
    // tau. Pairing the wavelength stratum with the direction stratum (the same index) made the
    // band albedo 1.2 % (4 sigma) high on this scene.
    Scratch s;
    // red edge: rho 0.05 -> 0.45 and tau 0.03 -> 0.43 between 700 and 750 nm
    s.write("leaf.dat", "400 0.05 0.03\n700 0.05 0.03\n750 0.45 0.43\n1000 0.45 0.43\n");
    s.write("m.matlib", "srm soil 0.2\nsrm leaf leaf.dat\n");
    // box RSR on [600, 800]: mean rho = (100 * 0.05 + 50 * 0.25 + 50 * 0.45) / 200 = 0.2
    s.write("rsr.csv", "wavelength_nm,box\n599.9,0\n600,1\n800,1\n800.1,0\n");
    DiscCanopy c;
    c.n = 1500;
    c.r = 0.06;  // LAI = 1500 pi 0.06^2 / 16 = 1.06
    s.write("scene.obj", c.obj());
    std::vector<std::string> sets = c.periodic_sets();
    sets.insert(sets.end(), {"sensor.type=albedo", "sampling.max_order=1", "sampling.rays_per_view=200000"});
    std::string job = kJob;
    job.replace(job.find("bands_nm = [650, 860]"), 21, "rsr = \"rsr.csv\"");
    job = without(job, kViewKeys);
    const auto band = s.run(job, sets);
    // the same canopy with constant leaves at the RSR means (rho 0.2, tau 0.18)
    s.write("flat.dat", "400 0.2 0.18\n1000 0.2 0.18\n");
    s.write("m2.matlib", "srm soil 0.2\nsrm leaf flat.dat\n");
    std::string job2 = kJob;
    job2.replace(job2.find("bands_nm = [650, 860]"), 21, "bands_nm = [700]");
    job2.replace(job2.find("m.matlib"), 8, "m2.matlib");
    job2 = without(job2, kViewKeys);
    sets.push_back("sampling.seed=2");
    const auto impulse = s.run(job2, sets);
    const double a = band.albedo->value[0], sa = band.albedo->stderr[0];
    const double b = impulse.albedo->value[0], sb = impulse.albedo->stderr[0];
    INFO("RSR albedo " << a << " +- " << sa << ", impulse at the mean " << b << " +- " << sb);
    CHECK(sa < 0.004 * a);  // precise enough to see a 1.2 % bias at 3 sigma
    CHECK(z_score(a, sa, b, sb) < 3);
}

TEST_CASE("identity: BRF-map pixel errors scale exactly with the soil, however dark", "[render]") {
    // Black leaves over a soil of reflectance q: every sample is q x (0 or 1), so each pixel's
    // mean and standard error are exactly proportional to q. A fixed-point accumulator rounded
    // the variance of dark pixels (q = 1e-4) to 0.
    Scratch s;
    DiscCanopy c;
    c.n = 300;
    s.write("scene.obj", c.obj());
    std::vector<std::string> sets = c.periodic_sets();
    sets.insert(sets.end(), {"output.image=\"map.exr\"", "sensor.pixels=[6, 6]", "sensor.view_zenith_deg=[0]",
                             "sampling.rays_per_view=20000", "spectral.bands_nm=[650]"});
    s.write("m.matlib", "srm soil 1e-4\nsrm leaf 0\n");
    const auto dark = s.run(kJob, sets);
    s.write("m.matlib", "srm soil 1\nsrm leaf 0\n");
    const auto bright = s.run(kJob, sets);
    REQUIRE(dark.view_images.size() == 1);
    const auto& d = dark.view_images[0];
    const auto& b = bright.view_images[0];
    int mixed = 0;
    for (std::size_t p = 0; p < d.radiance.size(); ++p) {
        INFO("pixel " << p << " dark " << d.radiance[p] << " +- " << d.stderr[p] << " bright " << b.radiance[p]
                      << " +- " << b.stderr[p]);
        CHECK(d.radiance[p] == Approx(1e-4 * b.radiance[p]).epsilon(1e-5));
        CHECK(d.stderr[p] == Approx(1e-4 * b.stderr[p]).epsilon(1e-4));
        mixed += b.stderr[p] > 0;
    }
    CHECK(mixed == int(d.radiance.size()));  // every pixel has sunlit and shaded samples
}

TEST_CASE("identity: more than max_transparent crossings is absorbed for view rays too", "[render]") {
    // A camera looking up through 70 stacked transparent discs at a white sky: each ray meets
    // more than 64 transparent surfaces in a row, so it is stopped and counted, never given
    // the sky as if it had escaped (a shadow ray in the same case is blocked).
    Scratch s;
    s.write("m.matlib", "transparent glass\n");
    std::ostringstream o;
    o << "usemtl glass\nv 0 0 1\n";
    for (int i = 0; i < 70; ++i) o << "v 0 0 " << 1 + 0.01 * i << "\ndisc -1 1 10\n";
    s.write("scene.obj", o.str());
    const char* job = R"([scene]
objects = "scene.obj"
materials = "m.matlib"
[spectral]
bands_nm = [650]
[sun]
irradiance = 0.0
[sky]
radiance = 1.0
[sensor]
type = "perspective"
position = [0, 0, -5]
look_at = [0, 0, 0]
fov_deg = 10.0
pixels = [4, 4]
samples_per_pixel = 4
)";
    const auto r = s.run(job);
    CHECK(r.views[0].brf.value[0] == 0.0);
    CHECK(r.stats.transparent_limited == 64);
    CHECK(has_warning(r, "transparent surfaces in a row"));
}

TEST_CASE("identity: reciprocity BRF(sun, view) = BRF(view, sun) on a periodic canopy", "[render]") {
    Scratch s;
    s.write("leaf.dat", "400 0.45 0.40\n900 0.45 0.40\n");
    s.write("m.matlib", "srm soil 0.25\nsrm leaf leaf.dat\n");
    DiscCanopy c;
    s.write("scene.obj", c.obj());
    std::vector<std::string> sets = c.periodic_sets();
    sets.insert(sets.end(), {"spectral.bands_nm=[650]", "sampling.rays_per_view=60000"});
    auto geometry = [&](double sz, double sa, double vz, double va) {
        std::vector<std::string> g = sets;
        g.push_back("sun.zenith_deg=" + std::to_string(sz));
        g.push_back("sun.azimuth_deg=" + std::to_string(sa));
        g.push_back("sensor.view_zenith_deg=[" + std::to_string(vz) + "]");
        g.push_back("sensor.view_azimuth_deg=[" + std::to_string(va) + "]");
        return g;
    };
    const auto fwd = s.run(kJob, geometry(25, 10, 55, 140));
    auto rev_sets = geometry(55, 140, 25, 10);
    rev_sets.push_back("sampling.seed=9");
    const auto rev = s.run(kJob, rev_sets);
    const auto& a = fwd.views[0];
    const auto& b = rev.views[0];
    INFO("fwd " << a.brf.value[0] << " +- " << a.brf.stderr[0] << " rev " << b.brf.value[0] << " +- "
                << b.brf.stderr[0]);
    CHECK(a.multiple.value[0] > 0.02);
    CHECK(z_score(a.brf.value[0], a.brf.stderr[0], b.brf.value[0], b.brf.stderr[0]) < 4);
    CHECK(z_score(a.single_collided.value[0], a.single_collided.stderr[0], b.single_collided.value[0],
                  b.single_collided.stderr[0]) < 4);
}

TEST_CASE("identity: periodic invariance under a shift modulo the tile and a raised reference plane", "[render]") {
    Scratch s;
    s.write("leaf.dat", "400 0.45 0.40\n900 0.45 0.40\n");
    s.write("m.matlib", "srm soil 0.25\nsrm leaf leaf.dat\n");
    DiscCanopy c;
    s.write("scene.obj", c.obj());
    DiscCanopy shifted = c;
    shifted.dx = 1.37;
    shifted.dy = -2.61;
    s.write("shifted.obj", shifted.obj());
    std::vector<std::string> sets = c.periodic_sets();
    sets.push_back("sampling.rays_per_view=40000");
    const auto base = s.run(kJob, sets);
    auto more = [&](std::vector<std::string> extra) {
        std::vector<std::string> g = sets;
        g.insert(g.end(), extra.begin(), extra.end());
        return g;
    };
    const auto moved = s.run(kJob, more({"scene.objects=\"shifted.obj\"", "sampling.seed=3"}));
    const auto raised = s.run(kJob, more({"sensor.reference_z=0.7", "sampling.seed=4"}));
    CHECK(raised.geometry.reference_z == 0.7);
    for (std::size_t v = 0; v < base.views.size(); ++v)
        for (std::size_t b = 0; b < 2; ++b) {
            const auto& x = base.views[v].brf;
            INFO("view " << v << " band " << b << " base " << x.value[b] << " shifted "
                         << moved.views[v].brf.value[b] << " raised " << raised.views[v].brf.value[b]);
            CHECK(z_score(x.value[b], x.stderr[b], moved.views[v].brf.value[b], moved.views[v].brf.stderr[b]) < 4);
            CHECK(z_score(x.value[b], x.stderr[b], raised.views[v].brf.value[b], raised.views[v].brf.stderr[b]) < 4);
        }
}

TEST_CASE("identity: a canopy translated to UTM-sized coordinates renders the same BRF", "[render]") {
    Scratch s;
    s.write("leaf.dat", "400 0.45 0.40\n900 0.45 0.40\n");
    s.write("m.matlib", "srm soil 0.25\nsrm leaf leaf.dat\n");
    DiscCanopy c;
    s.write("scene.obj", c.obj());
    DiscCanopy far = c;
    far.translate = {512345.0, 5123456.0, 0.0};
    s.write("far.obj", far.obj());
    std::vector<std::string> a_sets = c.periodic_sets(), b_sets = far.periodic_sets();
    for (auto* v : {&a_sets, &b_sets}) v->push_back("sampling.rays_per_view=40000");
    b_sets.push_back("scene.objects=\"far.obj\"");
    b_sets.push_back("sampling.seed=6");
    const auto a = s.run(kJob, a_sets);
    const auto b = s.run(kJob, b_sets);
    for (std::size_t v = 0; v < a.views.size(); ++v)
        for (std::size_t k = 0; k < 2; ++k) {
            INFO("view " << v << " band " << k << ": " << a.views[v].brf.value[k] << " vs " << b.views[v].brf.value[k]);
            CHECK(z_score(a.views[v].brf.value[k], a.views[v].brf.stderr[k], b.views[v].brf.value[k],
                          b.views[v].brf.stderr[k]) < 4);
        }
}

TEST_CASE("identity: brf = unscattered + single_uncollided + single_collided + multiple", "[render]") {
    // With a sky, rays that reach the sky through gaps without scattering (order 0) are tallied
    // as `unscattered` (a camera looking up sees them), so the four components close the total.
    Scratch s;
    s.write("leaf.dat", "400 0.45 0.40\n900 0.45 0.40\n");
    s.write("m.matlib", "srm soil 0.25\nsrm leaf leaf.dat\n");
    DiscCanopy c;
    s.write("scene.obj", c.obj());
    std::vector<std::string> sets = c.periodic_sets();
    sets.insert(sets.end(), {"sky.radiance=0.3", "sampling.rays_per_view=5000"});
    const auto r = s.run(kJob, sets);
    for (const auto& v : r.views)
        for (std::size_t b = 0; b < 2; ++b) {
            const double sum = v.unscattered.value[b] + v.single_uncollided.value[b] + v.single_collided.value[b] +
                               v.multiple.value[b];
            CHECK(sum == Approx(v.brf.value[b]).epsilon(1e-5));  // float sums per sample
        }
    // looking up through the canopy from below the leaves, the sky is seen directly
    const char* up = R"([scene]
objects = "scene.obj"
materials = "m.matlib"
[spectral]
bands_nm = [650]
[sun]
irradiance = 0.0
[sky]
radiance = 1.0
[sensor]
type = "perspective"
position = [2, 2, 0.1]
look_at = [2, 2, 5]
fov_deg = 40.0
pixels = [8, 8]
)";
    const auto p = s.run(up, {"scene.periodic=true", "scene.tile=[0, 0, 4, 4]"});
    CHECK(p.views[0].unscattered.value[0] > 0.1);
    CHECK(p.views[0].unscattered.value[0] + p.views[0].single_collided.value[0] + p.views[0].multiple.value[0] +
              p.views[0].single_uncollided.value[0] ==
          Approx(p.views[0].brf.value[0]).epsilon(1e-5));
}

TEST_CASE("periodic set-up: geometry beyond one tile is refused, overlapping copies and a missing tile warned", "[render]") {
    Scratch s;
    s.write("m.matlib", "srm soil 0.25\nsrm leaf 0.4\n");
    DiscCanopy c;
    c.n = 50;
    s.write("scene.obj", c.obj());
    // the canopy spans [0, 4]^2: a 1 m tile puts it more than a tile width beyond
    CHECK_THROWS_WITH(s.run(kJob, {"scene.periodic=true", "scene.tile=[0, 0, 1, 1]"}),
                      Catch::Contains("more than one tile width beyond the tile"));
    const auto small = s.run(kJob, {"scene.periodic=true", "scene.tile=[0, 0, 3, 3]", "sampling.rays_per_view=100"});
    CHECK(has_warning(small, "neighbouring copies of the scene overlap"));
    const auto notile = s.run(kJob, {"scene.periodic=true", "sampling.rays_per_view=100"});
    CHECK(has_warning(notile, "periodic scene without scene.tile"));
    CHECK(notile.geometry.periodic);
    CHECK(notile.geometry.tile[2] > notile.geometry.tile[0]);
}
