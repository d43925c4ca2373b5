#pragma once
// NativeScene (bind_scene.cpp): a scene description made in memory or read from files, and the
// io::PreparedScene built from it, which render (bind_render.cpp) uses.
#include <functional>
#include <memory>
#include <string>

#include "ararat/io/results.hpp"

namespace ararat::python {

struct NativeScene {
    SceneDescription d;
    std::string name;  ///< stands for the scene file in messages and in the results
    std::shared_ptr<const io::PreparedScene> built;  ///< null until built; reset by changed()

    explicit NativeScene(std::string scene_name);
    /// Every change to `d` calls this: the built scene no longer matches it.
    void changed() { built.reset(); }
    /// The built scene, building it now (GIL released) if needed. Call with the GIL held.
    std::shared_ptr<const io::PreparedScene> prepared(int threads);
    /// The DEM raster reader for tools: in-memory rasters first, then files (GDAL).
    static std::function<DemRaster(const DemDesc&)> dem_loader();
};

}  // namespace ararat::python
