#pragma once
/// \file
/// The run's materials from a parsed scene (docs/scene-format.md, "Material library"): one
/// MaterialTable entry per SceneDescription material, in the same index order, so that
/// primitives' material indices address it directly. C++ and Python callers build their
/// materials here. Materials no surface reaches (directly, through a mix or a material map)
/// become black placeholders and are never checked; reached ones must be defined and valid.
/// Images (material maps) are read through a caller-supplied loader, so this layer needs no
/// image library.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/spectrum.hpp"
#include "ararat/materials/material_table.hpp"
#include "ararat/materials/vpd.hpp"
#include "ararat/scene/scene_description.hpp"

namespace ararat {

/// A raster of raw pixel values (digital numbers), row-major, first row first.
struct DnImage {
    int cols = 0, rows = 0;
    std::vector<double> dn;
};

/// A multi-channel float raster: channel c, row r, column k at (c * rows + r) * cols + k, first
/// row first; channel names as the file gives them ("" if none).
struct FloatImage {
    int cols = 0, rows = 0;
    std::vector<std::string> channels;
    std::vector<float> values;
};

struct MaterialBuildOptions {
    std::vector<std::string> ground_materials;  ///< scene.ground_materials (names)
    std::string job_source;                     ///< for errors about ground_materials
    /// Reads an image's first channel as raw digital numbers; throws IoError. Needed only when
    /// a surface uses a material map.
    std::function<DnImage(const std::string& path)> load_dn_image;
    /// Reads every channel of an image as floats; throws IoError. Needed only when a surface
    /// uses a reflectance map (`srmmap`).
    std::function<FloatImage(const std::string& path)> load_image;
};

/// The wavelength range a band samples: its centre (impulse) or its RSR support.
inline std::pair<double, double> band_range(const Waveband& b) {
    if (b.is_impulse()) return {b.centre_nm, b.centre_nm};
    return {b.rsr.x.front(), b.rsr.x.back()};
}

/// A warning when a band reaches outside a tabulated spectrum (its end values are used there).
inline void check_spectrum_range(const Tabulated& f, const std::string& what, const WavebandSet& bands,
                                 std::vector<std::string>& warnings) {
    if (f.x.size() < 2) return;  // a constant
    for (const auto& b : bands.bands) {
        const auto [lo, hi] = band_range(b);
        if (lo < f.x.front() - 1e-9 || hi > f.x.back() + 1e-9) {
            char buf[256];
            std::snprintf(buf, sizeof buf, "%s: band '%s' (%g-%g nm) reaches outside its spectrum (%g-%g nm); "
                          "the value at the nearest end is used there", what.c_str(), b.name.c_str(), lo, hi,
                          f.x.front(), f.x.back());
            warnings.push_back(buf);
        }
    }
}

/// The wavelength-independent VPD parameters of a `vpd` line (the reader checked the keys and
/// that every value but omega is a number): phase by theta (Henyey-Greenstein), a1 (two
/// Legendre terms) or leaf_rho/leaf_tau (bi-Lambertian leaves); leaf angles by chi (Goudriaan)
/// or kappa1/kappa2; lad, radius; multiple, hotspot (0 or 1).
inline brdf::VpdParams vpd_params(const MaterialDesc& m, const std::string& where) {
    std::map<std::string, double> v;
    for (const auto& [k, x] : m.params)
        if (k != "omega") v[k] = std::stod(x);
    auto has = [&](const char* k) { return v.count(k) != 0; };
    auto bad = [&](const std::string& msg) { throw JobError(where, 0, "material '" + m.name + "': " + msg); };
    brdf::VpdParams p;
    const int phases = int(has("theta")) + int(has("a1")) + int(has("leaf_rho") || has("leaf_tau"));
    if (phases > 1) bad("give one phase function: theta (Henyey-Greenstein), a1 (Legendre) or leaf_rho/leaf_tau");
    if (has("a1")) p.phase = brdf::VpdPhase::legendre(v["a1"]);
    else if (has("leaf_rho") || has("leaf_tau")) p.phase = brdf::VpdPhase::bilambertian(v["leaf_rho"], v["leaf_tau"]);
    else p.phase = brdf::VpdPhase::henyey_greenstein(has("theta") ? v["theta"] : 0.0);
    if (has("chi") && (has("kappa1") || has("kappa2"))) bad("give chi or kappa1/kappa2, not both");
    if (has("chi")) {
        if (!(v["chi"] >= -0.4 && v["chi"] <= 0.6)) bad("chi = " + std::to_string(v["chi"]) + " must be in [-0.4, 0.6]");
        const brdf::VpdKappas k = brdf::vpd_kappas_from_chi(v["chi"]);
        p.kappa1 = k.kappa1;
        p.kappa2 = k.kappa2;
    } else if (has("kappa1") || has("kappa2")) {
        if (!has("kappa1") || !has("kappa2")) bad("give both kappa1 and kappa2");
        p.kappa1 = v["kappa1"];
        p.kappa2 = v["kappa2"];
    }
    if (!has("lad")) bad("vpd parameter 'lad' (leaf area density, m^2/m^3) missing");
    if (!has("radius")) bad("vpd parameter 'radius' (sun-fleck radius, m) missing");
    p.lambda = v["lad"];
    p.radius = v["radius"];
    for (const char* flag : {"multiple", "hotspot"})
        if (has(flag) && v[flag] != 0 && v[flag] != 1) bad(std::string(flag) + " must be 0 or 1");
    p.multiple = !has("multiple") || v["multiple"] != 0;
    p.hotspot = !has("hotspot") || v["hotspot"] != 0;
    return p;
}

/// The texel materials of material map i: its image's DNs through its `DN material` lines.
inline MaterialMap material_map(const SceneDescription& d, std::uint32_t i, const MaterialBuildOptions& opt) {
    const MaterialDesc& m = d.materials[i];
    const std::string where = d.location(m.loc);
    if (!opt.load_dn_image)
        throw JobError(where, 0, "material map '" + m.name + "': this build cannot read images (no image loader)");
    const DnImage im = opt.load_dn_image(m.image);
    if (im.cols <= 0 || im.rows <= 0 || im.dn.size() != std::size_t(im.cols) * std::size_t(im.rows))
        throw JobError(m.image, 0, "material map '" + m.name + "': the image is empty");
    std::map<int, std::uint32_t> by_dn;
    for (const auto& [dn, name] : m.dn_materials) {
        std::uint32_t found = kNone;
        for (std::uint32_t j = 0; j < d.materials.size(); ++j)
            if (d.materials[j].name == name) found = j;
        if (found == kNone)
            throw JobError(where, 0, "material map '" + m.name + "': DN " + std::to_string(dn) +
                                         " names undefined material '" + name + "'");
        by_dn[dn] = found;
    }
    MaterialMap map;
    map.cols = im.cols;
    map.rows = im.rows;
    map.texels.resize(im.dn.size());
    for (std::size_t p = 0; p < im.dn.size(); ++p) {
        const double v = im.dn[p];
        const auto it = v == double(int(v)) ? by_dn.find(int(v)) : by_dn.end();
        if (it == by_dn.end()) {
            char buf[160];
            std::snprintf(buf, sizeof buf, "material map '%s': pixel (row %zu, column %zu) has DN %g, which no "
                          "'DN material' line names", m.name.c_str(), p / std::size_t(im.cols),
                          p % std::size_t(im.cols), v);
            throw JobError(m.image, 0, buf);
        }
        map.texels[p] = it->second;
    }
    return map;
}

/// The heights of bump map i: its image's values times its height scale.
inline BumpMap bump_map(const SceneDescription& d, std::uint32_t i, const MaterialBuildOptions& opt) {
    const MaterialDesc& m = d.materials[i];
    const std::string where = d.location(m.loc);
    if (m.components.empty() || !std::isfinite(m.bump_height))
        throw JobError(where, 0, "bump map '" + m.name + "': give material=NAME (the material under the map) and "
                                 "height=H (metres per image unit) to render it");
    if (!opt.load_dn_image)
        throw JobError(where, 0, "bump map '" + m.name + "': this build cannot read images (no image loader)");
    const DnImage im = opt.load_dn_image(m.image);
    if (im.cols <= 0 || im.rows <= 0 || im.dn.size() != std::size_t(im.cols) * std::size_t(im.rows))
        throw JobError(m.image, 0, "bump map '" + m.name + "': the image is empty");
    BumpMap b;
    b.cols = im.cols;
    b.rows = im.rows;
    b.height.resize(im.dn.size());
    for (std::size_t p = 0; p < im.dn.size(); ++p) b.height[p] = float(im.dn[p] * m.bump_height);
    b.along_u = m.bump_mode != "v";
    b.along_v = m.bump_mode != "u";
    return b;
}

/// The wavelength in a channel name such as "650nm" or "650.5 nm" (0 if none).
inline double channel_wavelength(const std::string& name) {
    char* end = nullptr;
    const double w = std::strtod(name.c_str(), &end);
    if (end == name.c_str() || !(w > 0) || !std::isfinite(w)) return 0;
    std::string rest(end);
    rest.erase(std::remove(rest.begin(), rest.end(), ' '), rest.end());
    return rest == "nm" ? w : 0;
}

/// The reflectance map of `srmmap` material i: the image's channels at the material's nm= (or
/// the channels' names, or one channel for every wavelength).
inline ReflectanceMap reflectance_map(const SceneDescription& d, std::uint32_t i, const MaterialBuildOptions& opt) {
    const MaterialDesc& m = d.materials[i];
    const std::string where = d.location(m.loc);
    if (!opt.load_image)
        throw JobError(where, 0, "reflectance map '" + m.name + "': this build cannot read images (no image loader)");
    const FloatImage im = opt.load_image(m.image);
    const std::size_t nc = im.channels.size(), np = std::size_t(im.cols) * std::size_t(im.rows);
    if (im.cols <= 0 || im.rows <= 0 || nc == 0 || im.values.size() != nc * np)
        throw JobError(m.image, 0, "reflectance map '" + m.name + "': the image is empty");
    ReflectanceMap r;
    r.cols = im.cols;
    r.rows = im.rows;
    if (!m.map_wavelengths.empty()) {
        r.nm = m.map_wavelengths;
    } else if (nc == 1) {
        r.nm = {550.0};  // one channel: the same reflectance at every wavelength
    } else {
        for (const auto& c : im.channels) r.nm.push_back(channel_wavelength(c));
        bool ok = std::all_of(r.nm.begin(), r.nm.end(), [](double w) { return w > 0; });
        for (std::size_t k = 1; ok && k < nc; ++k) ok = r.nm[k] > r.nm[k - 1];
        if (!ok)
            throw JobError(where, 0, "reflectance map '" + m.name + "': the image has " + std::to_string(nc) +
                                         " channels whose names are not increasing wavelengths ('650nm' ...): "
                                         "give them with nm=W1,W2,...");
    }
    if (r.nm.size() != nc)
        throw JobError(where, 0, "reflectance map '" + m.name + "': nm= lists " + std::to_string(r.nm.size()) +
                                     " wavelengths but the image has " + std::to_string(nc) + " channels");
    r.rho.resize(nc * np);
    for (std::size_t t = 0; t < np; ++t)
        for (std::size_t c = 0; c < nc; ++c) r.rho[t * nc + c] = im.values[c * np + t];
    return r;
}

/// The materials of scene d for the run's bands, in d's index order. used_by_primitives: the
/// materials primitives name (io::materials_used_by_primitives); warnings collects spectra that
/// do not cover a band. Throws JobError (or the loader's IoError) naming the file and line.
inline MaterialTable build_materials(const SceneDescription& d, const std::vector<char>& used_by_primitives,
                                     const WavebandSet& bands, const MaterialBuildOptions& opt,
                                     std::vector<std::string>& warnings) {
    const std::vector<char> used = reachable_materials(d, used_by_primitives);
    MaterialTable table(bands);
    std::vector<std::uint32_t> maps;
    for (std::uint32_t i = 0; i < d.materials.size(); ++i) {
        const MaterialDesc& m = d.materials[i];
        const std::string where = m.loc.line ? d.location(m.loc) : (d.files.empty() ? "" : d.files[0]);
        if (!used[i]) {
            if (m.kind == MaterialDesc::Kind::matmap) {  // keeps the index order; never resolved
                table.add_transparent(m.name);
                continue;
            }
            table.add_lambertian(m.name, {}, {}, -1, where);
            continue;
        }
        if (!m.defined)
            throw JobError(d.files.empty() ? "" : d.files[0], 0,
                           "material '" + m.name + "' is used by the scene but defined in none of its material "
                           "libraries (add it to a matlib, or list the library in [scene] materials)");
        switch (m.kind) {
            case MaterialDesc::Kind::srm:
                table.add_lambertian(m.name, m.reflectance, m.transmittance, m.p_transmit, where);
                check_spectrum_range(m.reflectance, where + ": material '" + m.name + "'", bands, warnings);
                if (!m.transmittance.x.empty())
                    check_spectrum_range(m.transmittance, where + ": material '" + m.name + "' (transmittance)",
                                         bands, warnings);
                break;
            case MaterialDesc::Kind::transparent: table.add_transparent(m.name); break;
            case MaterialDesc::Kind::mix: {
                // A mixture of bi-Lambertian materials is bi-Lambertian with the weighted
                // spectra (weights normalised to sum 1); evaluated on the union of wavelengths.
                // Any other mixture is a mixture model (one-sample selection by weight).
                const bool all_srm = std::all_of(m.components.begin(), m.components.end(), [&](std::uint32_t c) {
                    return d.materials[c].kind == MaterialDesc::Kind::srm;
                });
                if (!all_srm) {
                    table.add_mix(m.name, m.components, m.weights, where);
                    break;
                }
                std::set<double> xs;
                double wsum = 0;
                for (std::size_t c = 0; c < m.components.size(); ++c) {
                    const MaterialDesc& k = d.materials[m.components[c]];
                    xs.insert(k.reflectance.x.begin(), k.reflectance.x.end());
                    xs.insert(k.transmittance.x.begin(), k.transmittance.x.end());
                    wsum += m.weights[c];
                }
                if (!(wsum > 0)) throw JobError(where, 0, "material '" + m.name + "': mix weights sum to zero");
                Tabulated r, t;
                for (double x : xs) {
                    double rv = 0, tv = 0;
                    for (std::size_t c = 0; c < m.components.size(); ++c) {
                        const MaterialDesc& k = d.materials[m.components[c]];
                        rv += m.weights[c] / wsum * (k.reflectance.x.empty() ? 0.0 : k.reflectance(x));
                        tv += m.weights[c] / wsum * (k.transmittance.x.empty() ? 0.0 : k.transmittance(x));
                    }
                    r.x.push_back(x), r.y.push_back(rv);
                    t.x.push_back(x), t.y.push_back(tv);
                }
                table.add_lambertian(m.name, r, t, -1, where);
                for (std::size_t c = 0; c < m.components.size(); ++c)
                    check_spectrum_range(d.materials[m.components[c]].reflectance,
                                         where + ": material '" + m.name + "' (component '" +
                                             d.materials[m.components[c]].name + "')",
                                         bands, warnings);
                break;
            }
            case MaterialDesc::Kind::rpv:
                table.add_rpv(m.name, m.rpv_rho0, m.rpv_k, m.rpv_theta, m.rpv_rhoc, where);
                break;
            case MaterialDesc::Kind::vpd: table.add_vpd(m.name, m.reflectance, vpd_params(m, where), where); break;
            case MaterialDesc::Kind::matmap:
                table.reserve_matmap(m.name);  // filled below, once every texel's material exists
                maps.push_back(i);
                break;
            case MaterialDesc::Kind::bump: table.add_bump(m.name, m.components.at(0), bump_map(d, i, opt), where); break;
            case MaterialDesc::Kind::reflectance_map: {
                ReflectanceMap r = reflectance_map(d, i, opt);
                const Tabulated range{r.nm, std::vector<double>(r.nm.size(), 0.0)};
                table.add_reflectance_map(m.name, std::move(r), where);
                check_spectrum_range(range, where + ": reflectance map '" + m.name + "'", bands, warnings);
                break;
            }
        }
    }
    for (std::uint32_t i : maps) table.set_matmap(i, material_map(d, i, opt), d.location(d.materials[i].loc));
    // `ground` in a matlib and scene.opt.ground_materials: surfaces of these materials are ground
    for (std::uint32_t i = 0; i < d.materials.size(); ++i)
        if (d.materials[i].ground) table.set_ground(i, true);
    for (const auto& g : opt.ground_materials) {
        std::uint32_t found = kNone;
        for (std::uint32_t i = 0; i < d.materials.size(); ++i)
            if (d.materials[i].name == g) found = i;
        if (found == kNone) {
            std::string names;
            for (const auto& m : d.materials) names += (names.empty() ? "" : ", ") + m.name;
            throw JobError(opt.job_source, 0, "scene.opt.ground_materials: no material '" + g + "' in the scene (it has: " +
                                              names + ")");
        }
        table.set_ground(found, true);
    }
    return table;
}
}  // namespace ararat
