// Canopy structure (ararat/tools/canopy_structure.hpp, `ararat lai`): LAI of generated disc
// canopies (exact), leaf-angle histograms against the spherical and planophile distributions
// (within binomial sampling error, and a chi-square test), the LAD profile (exact splits of a
// triangle and a disc between layers; it integrates to the LAI), clones, ground, solids, errors.
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/math.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/tools/canopy_structure.hpp"
#include "catch.hpp"
#include "stat_util.hpp"
#include "test_reader_util.hpp"

using ararat::kPi;
using ararat::io::SceneDescription;
using ararat::tools::canopy_structure;
using ararat::tools::CanopyOptions;
using ararat::tools::CanopyStructure;
using reader_test::TempDir;

namespace {

enum class Angles { spherical, planophile };

/// N discs of radius r, centres uniform in [0, side]^2 x [z0, z1], normals with the given
/// leaf-angle distribution (azimuth uniform), material `leaf`; seeded.
std::string disc_canopy(int n, double r, double side, double z0, double z1, Angles a, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::ostringstream s;
    s.precision(17);
    s << "usemtl leaf\n";
    for (int i = 0; i < n; ++i) {
        double cos_t;
        if (a == Angles::spherical) {
            cos_t = u(rng);  // uniform over the upper hemisphere: g(theta) = sin(theta)
        } else {
            for (;;) {  // de Wit planophile g(theta) = (2/pi)(1 + cos 2 theta): rejection, envelope 4/pi
                const double t = u(rng) * kPi / 2;
                if (u(rng) * 2.0 < 1.0 + std::cos(2 * t)) {
                    cos_t = std::cos(t);
                    break;
                }
            }
        }
        const double sin_t = std::sqrt(1 - cos_t * cos_t), phi = 2 * kPi * u(rng);
        const double x = side * u(rng), y = side * u(rng), z = z0 + (z1 - z0) * u(rng);
        s << "v " << x << " " << y << " " << z << "\nv " << sin_t * std::cos(phi) << " " << sin_t * std::sin(phi) << " "
          << cos_t << "\ndisc -2 -1 " << r << "\n";
    }
    return s.str();
}

SceneDescription read(const TempDir& dir, const std::string& obj, const std::string& matlib = "srm leaf 0.5\n") {
    const std::string lib = dir.write("m.matlib", matlib);
    const std::string f = dir.write("s.obj", obj);
    ararat::io::ReadOptions ro;
    ro.material_libraries = {lib};
    return ararat::io::read_scene(f, ro);
}

const ararat::tools::MaterialCanopy* find(const CanopyStructure& c, const std::string& name) {
    for (const auto& m : c.materials)
        if (m.name == name) return &m;
    return nullptr;
}

double sum_lad(const CanopyStructure& c) {
    double s = 0;
    for (double v : c.lad) s += v * c.dz;
    return s;
}

/// Per bin, |observed - expected| within k = 4 binomial standard errors (n equal-area leaves),
/// and a chi-square test of the counts at the 1e-4 level.
void check_histogram(const CanopyStructure& c, int n, const std::vector<double>& p) {
    REQUIRE(c.angle_fraction.size() == p.size());
    std::vector<double> obs, expd;
    double psum = 0;
    for (std::size_t k = 0; k < p.size(); ++k) {
        psum += p[k];
        const double se = std::sqrt(p[k] * (1 - p[k]) / n);
        INFO("bin " << k << ": observed " << c.angle_fraction[k] << ", expected " << p[k] << " +- " << se);
        CHECK(std::abs(c.angle_fraction[k] - p[k]) <= 4 * se);
        obs.push_back(c.angle_fraction[k] * n);
        expd.push_back(p[k] * n);
    }
    CHECK(psum == Approx(1.0).epsilon(1e-12));
    const auto chi = ararat::test::chi_square(obs, expd);
    INFO("chi2 " << chi.statistic << " dof " << chi.dof << " p " << chi.p_value);
    CHECK(chi.p_value > 1e-4);
}

}  // namespace

TEST_CASE("lai: a spherical disc canopy: LAI exact, leaf angles sin(theta), profile integrates to the LAI",
          "[vtk][lai]") {
    TempDir dir;
    const int n = 20000;
    const double r = 0.05, side = 10;
    const SceneDescription d = read(dir, disc_canopy(n, r, side, 1.0, 3.0, Angles::spherical, 20240611));
    CanopyOptions o;
    o.tile = std::array<double, 4>{0, 0, side, side};
    const CanopyStructure c = canopy_structure(d, o);
    const double lai = n * kPi * r * r / (side * side);
    CHECK(c.lai == Approx(lai).epsilon(1e-12));
    CHECK(c.ground_area == side * side);
    CHECK(c.leaves == std::uint64_t(n));
    REQUIRE(c.materials.size() == 1);
    CHECK(c.materials[0].name == "leaf");
    CHECK(c.materials[0].lai == Approx(lai).epsilon(1e-12));
    CHECK(c.materials[0].flat_primitives == std::uint64_t(n));
    // 18 bins of 5 degrees; spherical: P(bin) = cos(lo) - cos(hi)
    std::vector<double> p;
    for (int k = 0; k < 18; ++k) p.push_back(std::cos(ararat::radians(5.0 * k)) - std::cos(ararat::radians(5.0 * (k + 1))));
    check_histogram(c, n, p);
    CHECK(c.mean_leaf_angle_deg == Approx(57.3).margin(0.5));  // 1 radian for the spherical distribution
    // the profile over the leaves' z extent holds all the area
    CHECK(sum_lad(c) == Approx(lai).epsilon(1e-12));
    CHECK(c.profile_lai == Approx(lai).epsilon(1e-12));
    CHECK(c.z_lo < 1.0);
    CHECK(c.z_lo > 1.0 - r);
    CHECK(c.z_hi > 3.0);
    CHECK(c.z_hi < 3.0 + r);
    // the centres are uniform in [1, 3]: the interior layers hold LAI / 2 per metre within sampling error
    o.z_range = std::array<double, 2>{1.0, 3.0};
    o.layers = 4;
    const CanopyStructure q = canopy_structure(d, o);
    CHECK(sum_lad(q) + (q.area_below + q.area_above) / q.ground_area == Approx(lai).epsilon(1e-12));
    for (double v : q.lad) CHECK(v == Approx(lai / 2).epsilon(0.05));  // 5000 leaves per layer: ~1.4 % s.e.
    // without the tile the footprint is the discs' xy bounds, a little larger than the tile
    const CanopyStructure f = canopy_structure(d);
    CHECK(!f.tile_given);
    CHECK(f.ground_area > side * side);
    CHECK(f.ground_area < (side + 2 * r) * (side + 2 * r));
    CHECK(f.leaf_area == Approx(c.leaf_area).epsilon(1e-12));
}

TEST_CASE("lai: a planophile disc canopy gives the planophile histogram (and fails the spherical one)",
          "[vtk][lai]") {
    TempDir dir;
    const int n = 20000;
    const SceneDescription d = read(dir, disc_canopy(n, 0.04, 5, 0.5, 1.5, Angles::planophile, 7));
    CanopyOptions o;
    o.tile = std::array<double, 4>{0, 0, 5, 5};
    o.angle_bins = 9;  // 10 degrees
    const CanopyStructure c = canopy_structure(d, o);
    CHECK(c.lai == Approx(n * kPi * 0.04 * 0.04 / 25).epsilon(1e-12));
    auto F = [](double t) { return 2 / kPi * (t + std::sin(2 * t) / 2); };  // planophile CDF
    std::vector<double> p, sph;
    for (int k = 0; k < 9; ++k) {
        const double lo = ararat::radians(10.0 * k), hi = ararat::radians(10.0 * (k + 1));
        p.push_back(F(hi) - F(lo));
        sph.push_back(std::cos(lo) - std::cos(hi));
    }
    check_histogram(c, n, p);
    // the same counts are far from the spherical distribution: the check can fail
    std::vector<double> obs, expd;
    for (int k = 0; k < 9; ++k) {
        obs.push_back(c.angle_fraction[std::size_t(k)] * n);
        expd.push_back(sph[std::size_t(k)] * n);
    }
    CHECK(ararat::test::chi_square(obs, expd).p_value < 1e-10);
    CHECK(c.mean_leaf_angle_deg == Approx(26.76).margin(0.5));  // de Wit planophile mean
}

TEST_CASE("lai: the profile splits a triangle and a disc between layers exactly", "[vtk][lai]") {
    TempDir dir;
    // a vertical right triangle over z in [0, 1]: cross-section 1 - z, area below h = h - h^2 / 2
    const SceneDescription t = read(dir, "usemtl leaf\nv 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n");
    CanopyOptions o;
    o.tile = std::array<double, 4>{0, 0, 1, 1};
    o.layers = 2;
    CanopyStructure c = canopy_structure(t, o);
    REQUIRE(c.lad.size() == 2);
    CHECK(c.z_lo == 0.0);
    CHECK(c.z_hi == 1.0);
    CHECK(c.lad[0] == Approx(0.375 / 0.5).epsilon(1e-14));
    CHECK(c.lad[1] == Approx(0.125 / 0.5).epsilon(1e-14));
    CHECK(c.angle_fraction[17] == 1.0);  // vertical: zenith 90 degrees, the last bin
    CHECK(c.mean_leaf_angle_deg == Approx(90.0));
    // a vertical disc of radius 1 centred at z = 0: area below h is pi (1/2 + (s sqrt(1-s^2) + asin s)/pi)
    const SceneDescription v = read(dir, "usemtl leaf\nv 0 0 0\nv 1 0 0\ndisc -2 -1 1\n");
    o.layers = 4;
    o.tile = std::array<double, 4>{-1, -1, 1, 1};
    c = canopy_structure(v, o);
    auto G = [](double s) { return 0.5 + (s * std::sqrt(1 - s * s) + std::asin(s)) / kPi; };
    REQUIRE(c.lad.size() == 4);
    CHECK(c.dz == 0.5);
    const double area = kPi;
    CHECK(c.lad[0] * 4 * 0.5 == Approx(area * G(-0.5)).epsilon(1e-13));
    CHECK(c.lad[1] * 4 * 0.5 == Approx(area * (0.5 - G(-0.5))).epsilon(1e-13));
    CHECK(c.lad[2] == Approx(c.lad[1]).epsilon(1e-13));
    CHECK(c.lad[3] == Approx(c.lad[0]).epsilon(1e-13));
    // a horizontal disc: all its area at one height; the profile is padded around it
    const SceneDescription h = read(dir, "usemtl leaf\nv 0 0 2\nv 0 0 1\ndisc -2 -1 0.5\n");
    o.layers = 5;
    o.tile.reset();
    c = canopy_structure(h, o);
    CHECK(c.z_lo == 1.5);
    CHECK(c.z_hi == 2.5);
    CHECK(c.ground_area == 1.0);  // the disc's xy bounds
    CHECK(c.lai == Approx(kPi * 0.25));
    CHECK(sum_lad(c) == Approx(c.lai).epsilon(1e-14));
    CHECK(c.lad[2] * c.dz == Approx(c.lai).epsilon(1e-14));  // the middle layer
    CHECK(c.angle_fraction[0] == 1.0);
}

TEST_CASE("lai: clones multiply the leaf area by the instance count, affine clones stretch discs", "[vtk][lai]") {
    TempDir dir;
    const std::string proto = "!{\n#define\ng plant\nusemtl leaf\n" + disc_canopy(50, 0.1, 1, 0, 1, Angles::spherical, 3) +
                              "v 0 0 0\nv 0.3 0 0.2\nv 0 0.3 0.5\nf -3 -2 -1\n!}\n";
    const SceneDescription one = read(dir, proto + "clone 0 0 0 plant\n");
    std::string many = proto;
    const int m = 12;
    for (int i = 0; i < m; ++i) many += "clone " + std::to_string(i % 4 * 2) + " " + std::to_string(i / 4 * 2) + " 0 Rz " + std::to_string(17 * i) + " plant\n";
    const SceneDescription d = read(dir, many);
    CanopyOptions o;
    o.tile = std::array<double, 4>{0, 0, 8, 6};
    const CanopyStructure c1 = canopy_structure(one, o), c = canopy_structure(d, o);
    CHECK(c1.instances == 1);
    CHECK(c.instances == std::uint64_t(m));
    CHECK(c.leaves == std::uint64_t(51 * m));
    CHECK(c.lai == Approx(m * c1.lai).epsilon(1e-12));
    CHECK(sum_lad(c) == Approx(c.lai).epsilon(1e-12));
    // rotations about z keep the zenith angles: the same histogram, times m
    for (std::size_t k = 0; k < c.angle_area.size(); ++k) CHECK(c.angle_area[k] == Approx(m * c1.angle_area[k]).epsilon(1e-9));
    // nested clones: a row of 3 plants cloned 4 times = 12 instances of the plant (+ 4 of the row)
    const SceneDescription nested = read(dir, proto + "!{\n#define\ng row\nclone 0 0 0 plant\nclone 2 0 0 plant\nclone 4 0 0 plant\n!}\n"
                                                   "clone 0 0 0 row\nclone 0 2 0 row\nclone 0 4 0 row\nclone 0 6 0 row\n");
    const CanopyStructure cn = canopy_structure(nested, o);
    CHECK(cn.instances == 16);
    CHECK(cn.lai == Approx(m * c1.lai).epsilon(1e-12));
    // a clone stretched by 2 along x doubles a horizontal disc's area (an ellipse)
    const SceneDescription s = read(dir, "!{\n#define\ng p\nusemtl leaf\nv 0 0 1\nv 0 0 1\ndisc -2 -1 1\n!}\n"
                                         "clone 0 0 0 Transform 2 0 0 0 1 0 0 0 1 p\n");
    o.tile = std::array<double, 4>{0, 0, 1, 1};
    const CanopyStructure cs = canopy_structure(s, o);
    CHECK(cs.leaf_area == Approx(2 * kPi).epsilon(1e-14));
    CHECK(cs.angle_fraction[0] == 1.0);
}

TEST_CASE("lai: ground is left out (planes, ground materials, --ground), --leaf picks materials, solids count half",
          "[vtk][lai]") {
    TempDir dir;
    const std::string lib = "srm leaf 0.5\nsrm bark 0.2\nsrm soil 0.1\nground soil\nsrm moss 0.3\n";
    const std::string obj = "usemtl soil\nv -1 -1 0\nv 3 -1 0\nv 3 3 0\nv -1 3 0\nf 1 2 3 4\n"  // 16 m2 of soil facets
                            "v 0 0 -0.01\nv 0 0 1\nplane -1 -2\n"                               // and a plane
                            "usemtl moss\nv 0 0 0.01\nv 0 0 1\ndisc -2 -1 0.5\n"
                            "usemtl leaf\nv 1 1 1\nv 0 0 1\ndisc -2 -1 0.5\nv 1 1 2\nv 1 0 0\ndisc -2 -1 0.5\n"
                            "usemtl bark\nv 1 1 0\nv 1 1 2\ncyl -2 -1 0.1\nv 0 0 3\nsph -1 0.5\n";
    const SceneDescription d = read(dir, obj, lib);
    const CanopyStructure c = canopy_structure(d);
    CHECK(c.ground_area == 16.0);  // the soil facets' footprint (ground counts for the footprint)
    const double disc = kPi * 0.25;
    const auto* soil = find(c, "soil");
    REQUIRE(soil);
    CHECK(soil->ground);
    CHECK(soil->leaf_area == 0.0);
    REQUIRE(find(c, "leaf"));
    CHECK(find(c, "leaf")->leaf_area == Approx(2 * disc));
    const auto* bark = find(c, "bark");
    REQUIRE(bark);
    CHECK(bark->solid_primitives == 2);
    CHECK(bark->solid_area == Approx(2 * kPi * 0.1 * 2 + 4 * kPi * 0.25).epsilon(1e-12));
    CHECK(bark->leaf_area == Approx(bark->solid_area / 2));
    CHECK(c.leaf_area == Approx(3 * disc + bark->leaf_area).epsilon(1e-12));
    CHECK(c.lai == Approx(c.leaf_area / 16).epsilon(1e-12));
    CHECK(c.profile_lai == Approx(3 * disc / 16).epsilon(1e-12));  // solids are not in the profile
    CHECK(c.ground_primitives == 3);                               // 2 soil facets and the plane
    bool noted = false;
    for (const auto& n : c.notes) noted = noted || n.find("half their surface area") != std::string::npos;
    CHECK(noted);
    // --ground moss, --leaf leaf: only the two leaf discs count
    CanopyOptions o;
    o.ground_materials = {"moss"};
    o.leaf_materials = {"leaf"};
    const CanopyStructure g = canopy_structure(d, o);
    CHECK(find(g, "moss")->ground);
    CHECK(!find(g, "bark")->leaf);
    CHECK(g.lai == Approx(2 * disc / 16).epsilon(1e-12));
    CHECK(g.leaves == 2);
    CHECK(g.angle_fraction[0] == Approx(0.5));
    CHECK(g.angle_fraction[17] == Approx(0.5));
    // errors: unknown names, a ground material as a leaf, bad options, no footprint
    o.leaf_materials = {"lef"};
    reader_test::require_error([&] { canopy_structure(d, o); }, "", "no material called 'lef'");
    o.leaf_materials = {"soil"};
    reader_test::require_error([&] { canopy_structure(d, o); }, "", "'soil' is ground");
    o = {};
    o.tile = std::array<double, 4>{0, 0, -1, 1};
    reader_test::require_error([&] { canopy_structure(d, o); }, "tile: ");
    const SceneDescription p = read(dir, "usemtl soil\nv 0 0 0\nv 0 0 1\nplane -1 -2\n", lib);
    reader_test::require_error([&] { canopy_structure(p); }, "", "no ground area");
    o.tile = std::array<double, 4>{0, 0, 2, 2};
    CHECK(canopy_structure(p, o).lai == 0.0);
    // a material that only planes (or DEMs) use is ground though not marked: moss under a plane
    const SceneDescription q = read(dir, "usemtl moss\nv 0 0 0\nv 0 0 1\nplane -1 -2\nusemtl leaf\nv 1 1 1\nv 0 0 1\ndisc -2 -1 0.5\n", lib);
    const CanopyStructure cq = canopy_structure(q, o);
    REQUIRE(find(cq, "moss"));
    CHECK(find(cq, "moss")->ground);
    CHECK(!find(cq, "moss")->leaf);
    CHECK(cq.lai == Approx(disc / 4));
    // a DEM is ground; with a raster reader its footprint is its samples' extent (pixel centres)
    dir.write("g.asc", "placeholder: the raster is made by the test's reader\n");
    const SceneDescription t = read(dir, "usemtl soil\ndem -filename g.asc -origin 10 20 5\nusemtl leaf\nv 12 21 6\nv 0 0 1\ndisc -2 -1 0.5\n", lib);
    CanopyOptions od;
    od.load_dem = [](const ararat::DemDesc&) {
        ararat::DemRaster r;
        r.cols = 4, r.rows = 3, r.x0 = 0, r.y0 = 3, r.dx = 1, r.dy = -1;
        r.heights.assign(12, 1.0f);
        return r;
    };
    const CanopyStructure ct = canopy_structure(t, od);
    CHECK(ct.ground_rect == std::array<double, 4>{10.5, 20.5, 13.5, 22.5});
    CHECK(ct.lai == Approx(disc / 6));
    CHECK(ct.ground_primitives == 1);
    // without one, the -origin point (as ararat info): the disc's footprint and the origin
    const CanopyStructure cu = canopy_structure(t);
    CHECK(cu.ground_rect == std::array<double, 4>{10, 20, 12.5, 21.5});
}
