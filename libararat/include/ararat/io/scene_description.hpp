#pragma once
/// \file
/// The scene description under its io:: names: io::read_scene (io/scene_reader.hpp) fills the
/// std-typed ararat::SceneDescription of ararat/scene/scene_description.hpp. The type is
/// defined in scene/ so that scene/ never depends on io/; these using-declarations keep
/// io::SceneDescription and its parts naming the same types.
#include "ararat/scene/scene_description.hpp"

namespace ararat::io {

using ararat::kNone;
using ararat::SourceLoc;
using ararat::PrimTag;
using ararat::TriangleDesc;
using ararat::DiscDesc;
using ararat::SphereDesc;
using ararat::CylinderDesc;
using ararat::EllipsoidDesc;
using ararat::SpheroidDesc;
using ararat::PlaneDesc;
using ararat::DemDesc;
using ararat::GroupDesc;
using ararat::CloneDesc;
using ararat::MaterialDesc;
using ararat::SceneDescription;

}  // namespace ararat::io
