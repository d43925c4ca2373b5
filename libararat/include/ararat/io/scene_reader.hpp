#pragma once
/// \file
/// Reader for the ARARAT/librat extended Wavefront dialect, plain OBJ, and the material library
/// (docs/scene-format.md). std types only; the implementation is ararat::scene_io.
///
/// Errors: every malformed statement throws ararat::ParseError (missing or unreadable files:
/// ararat::IoError) whose what() is "file:line: message". Harmless oddities (ignored plain-OBJ
/// statements, the first primitive before any `usemtl`, duplicate group names...) become
/// "file:line: message" strings in SceneDescription::warnings (at most kMaxWarnings of them).
///
/// Semantics decided here (see also ararat/scene/scene_description.hpp):
/// - Materials: SceneDescription::materials[0] is the built-in WHITE (srm, rho = 1) and [1] is
///   TRANSPARENT; they always exist. A primitive with no `usemtl` in effect (none yet, or none at
///   its box level since an outer box closed) gets WHITE, with one warning per scene.
///   A name defined twice keeps its first definition (warning), so libraries given in
///   ReadOptions::material_libraries (loaded first) take precedence over the object's `mtllib`.
///   The same library file loaded twice is read once.
/// - `usemtl` applies to everything that follows, including nested boxes; a `usemtl` inside a
///   box ends when the box closes. `#include` parses in place: an included file's top-level
///   `usemtl` stays in effect after it; its `!{ !}` must balance within that file.
/// - Groups: `g NAME` names the innermost open box (the root outside any box). A name already
///   used by another group gives a warning and clones keep resolving to the first group of that
///   name (as the old readers did). A clone must name a group defined earlier; naming a group
///   that is still open (the clone is inside it, directly or through nested boxes) is recursion
///   and an error.
/// - Clone transforms: rotations (and `Transform`, and a bare legacy z-angle) compose in the
///   order written, each applied after the previous ones, then the translation:
///   T = translate(t) * R_n * ... * R_1. The prototype is the target group *with* its own
///   `transformation_matrix` transform, without its ancestors' transforms.
/// - `transformation_matrix` statements compose in order (a later one applies after the earlier
///   ones) into the enclosing group's transform, which maps the group's contents (primitives,
///   sub-groups, clones) into its parent's coordinates. Forms: `scale s`, `translate tx ty tz`,
///   `rotate_about_{x,y,z}_axis deg`, `scale_differential sx sy sz`, 12 numbers (3x3 by columns,
///   then translation; also the legacy spelling `transformation_matrix transformation_matrix
///   ...`), and the legacy `scale_fix_point s px py pz`, `scale_differential_fix_point sx sy sz
///   px py pz`, `rotate_about_{x,y,z}_axis_fix_point deg px py pz`,
///   `rotate_about_arbitrary_axis ax ay az deg px py pz`. Singular matrices are errors.
/// - Faces: `f` (alias `fo`) with n >= 3 vertices is fan-triangulated into n-2 triangles, all
///   kept. A zero-area triangle is an error; in a polygon (n > 3) a degenerate fan triangle is
///   dropped with a warning, and a polygon whose triangles are all degenerate is an error.
/// - Plain OBJ: `vn`, `vt`, `vp` are counted and ignored (the `i/t/n` parts of a face are
///   checked to be integers and ignored); `o`, `s`, `l`, `p` are ignored; `v x y z w` and
///   `v x y z r g b` keep x y z; one warning per ignored keyword per file. `g a b` uses `a`.
///   A library whose file name ends in `.mtl` is read as a Wavefront MTL file: `newmtl NAME`
///   defines a Lambertian srm with rho = mean(Kd) (1 without Kd); other MTL statements are
///   ignored with one warning.
/// - Not supported (an error, never a silent drop): `vsph`, `vcyl`, `vell`, `vspheroid`, `blp`.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "ararat/io/scene_description.hpp"

namespace ararat::io {

/// Warnings kept in SceneDescription::warnings; later ones are counted in a final warning.
inline constexpr std::size_t kMaxWarnings = 100;

struct ReadOptions {
    /// Material libraries loaded before the object file (e.g. from the job), in order.
    /// Relative paths: from the current directory, then $MATLIB.
    std::vector<std::string> material_libraries;
    /// Search folder after the referring file's folder; empty = the MATLIB environment variable.
    std::string matlib_env;
    /// true: `usemtl` of an undefined name is an error, and at the end of read_scene /
    /// parse_scene_text every material that surfaces use is range-checked
    /// (check_surface_materials). false: an undefined name becomes a MaterialDesc with
    /// defined = false (a later library definition fills it in) and nothing is range-checked.
    bool require_materials = true;
};

/// Reads an extended-Wavefront (or plain OBJ) object file and everything it includes.
/// `#include`: relative to the including file's folder, then the current directory.
/// `mtllib` and `dem -filename`: relative to the object file's folder, then matlib_env.
/// Throws ParseError / IoError ("file:line: message").
SceneDescription read_scene(const std::string& path, const ReadOptions& options = {});

/// The same from text in memory (tests, fuzzing); display_name appears in messages and in
/// SceneDescription::files[0]. `#include`, `mtllib` and `dem` resolve from the current directory.
SceneDescription parse_scene_text(std::string_view text, const std::string& display_name,
                                  const ReadOptions& options = {});

/// Loads a material library (docs/scene-format.md) into `into` (adding the built-ins if missing).
/// Relative `path`: from the current directory, then matlib_env ($MATLIB when empty). Files
/// named inside resolve from the library's folder, then matlib_env.
void read_material_library(const std::string& path, SceneDescription& into,
                           const std::string& matlib_env = "");

/// The same from text in memory; file names inside resolve from the current directory, then
/// matlib_env.
void parse_material_library_text(std::string_view text, const std::string& display_name,
                                 SceneDescription& into, const std::string& matlib_env = "");

/// Range check of the materials that rendered primitives use (directly, through `mix` components and
/// `matmap` entries; not RPV parameter carriers): srm reflectance and transmittance in [0, 1]
/// and rho + tau <= 1 at every tabulated wavelength, matmap names defined. Throws ParseError at
/// the material's definition line. Called by read_scene when require_materials is set.
void check_surface_materials(const SceneDescription& scene);

/// One flag per entry of scene.materials: 1 if some rendered primitive (or DEM) uses it
/// directly (not through mix components or matmap entries). Primitives of `#define` groups
/// that nothing clones are not rendered (rendered_groups), so their materials are not used.
std::vector<char> materials_used_by_primitives(const SceneDescription& scene);

/// Index of the material called `name`, or kNone.
std::uint32_t find_material(const SceneDescription& scene, std::string_view name);
/// Index of the first group called `name`, or kNone.
std::uint32_t find_group(const SceneDescription& scene, std::string_view name);

}  // namespace ararat::io
