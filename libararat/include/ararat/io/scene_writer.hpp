#pragma once
/// \file
/// Writer of the extended Wavefront dialect and its material library: the inverse of
/// io/scene_reader.hpp (docs/scene-format.md#writing-scenes). std types only; the
/// implementation is ararat::scene_io.
///
/// What is written, for a SceneDescription d and an object file path:
/// - the object file: `mtllib`, then the group tree of d.groups as nested `!{ !}` boxes (`g`,
///   `#define`, one 12-number `transformation_matrix`), every primitive in its group's box,
///   every clone as `clone tx ty tz [Transform m00 .. m22] NAME`, `usemtl` wherever the
///   material changes, and every vertex as `v` in d's order (with its `!n` and `!local`),
///   written just before the first statement that names it, with absolute indices;
/// - the material library (WriteSceneOptions::matlib): every defined material, dependencies
///   first, then `ground` lines; the built-ins WHITE and TRANSPARENT are not defined there;
/// - beside the library, one file per tabulated spectrum (`STEM.NAME[.KEY].dat`) and per
///   material map (`STEM.NAME.matmap`), STEM being the library's file name without extension.
///
/// The fixed point: for d = read_scene(f), read_scene(written objects) equals d field by field
/// (vertices bit for bit, every primitive list in its order, groups, clones, materials), except
/// SceneDescription::files, warnings and SourceLoc, the spelling of resolved paths (the same
/// files, named as PathStyle says) and the file name of a `vpd omega=FILE` parameter (the
/// spectrum itself is kept). A -0 in a group or clone matrix may read back as +0.
///
/// Every file is written to a temporary name in its folder and renamed into place once all of
/// them are complete, the object file last: an error never leaves a partial file over an
/// existing one. Errors: ararat::IoError (a file that cannot be written) and ararat::Error
/// (what the format cannot express: a blank or '#' in a name or path, a non-finite number, an
/// index out of range), naming the file.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ararat/io/scene_description.hpp"

namespace ararat::io {

/// How DEM rasters, images and a material library outside the object file's folder are named.
enum class PathStyle {
    absolute,  ///< absolute paths (the written files can move, the data they name cannot)
    relative,  ///< relative to the naming file's folder, symbolic links resolved (the whole tree can move)
};

struct WriteSceneOptions {
    /// Path of the material library to write; "" = the object file's path with extension .matlib.
    std::string matlib;
    /// Significant digits of vertex coordinates; 17 or more = the shortest text that reads back
    /// as the same double. Every other number is always written exactly.
    int precision = 17;
    PathStyle paths = PathStyle::absolute;
    /// Writes a DEM raster held in memory (DemDesc::raster, e.g. a DEM made from a numpy array)
    /// to `path` as a file the reader reads back (the GDAL adapter's GeoTIFF writer). Such DEMs
    /// are written as `dem -filename OBJSTEM.demK.tif` beside the object file (K from 1, in the
    /// order of SceneDescription::dems); without this function write_scene refuses them.
    std::function<void(const DemRaster& raster, const std::string& path)> write_dem_raster;
};

/// One file of a written scene: its path and its whole text, or (for a DEM held in memory) the
/// raster to write there with WriteSceneOptions::write_dem_raster.
struct SceneFile {
    std::string path, text;
    std::shared_ptr<const DemRaster> raster;
};

/// What write_scene wrote.
struct WrittenScene {
    std::string objects, matlib;
    std::vector<std::string> files;  ///< every file written: objects, matlib, then spectra and maps
};

/// The files write_scene writes, in memory: the object file first, the material library
/// second, then the spectrum and material-map files. Nothing is written. Throws ararat::Error.
std::vector<SceneFile> scene_files(const SceneDescription& d, const std::string& objects_path,
                                   const WriteSceneOptions& options = {});

/// Writes d as an object file at objects_path, its material library and the files the library
/// names (scene_files), atomically file by file. The folders must exist. Throws IoError /
/// Error naming the file.
WrittenScene write_scene(const SceneDescription& d, const std::string& objects_path,
                         const WriteSceneOptions& options = {});

}  // namespace ararat::io
