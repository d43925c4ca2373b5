#pragma once
// Helpers of the VTK adapter: VTK errors as exceptions, Mesh -> vtkPolyData, temporary files.
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkIdTypeArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkObject.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkTypeInt32Array.h>
#include <vtkTypeInt64Array.h>

#include <string>

#include "ararat/io/scene_description.hpp"
#include "scene_mesh.hpp"

namespace ararat::vtk_detail {

/// Collects the messages of ErrorEvent (and WarningEvent) of the objects it observes, so that
/// VTK's complaints become the text of an ararat::Error instead of lines on stderr.
class ErrorCatcher : public vtkCommand {
public:
    static ErrorCatcher* New() { return new ErrorCatcher; }
    void Execute(vtkObject*, unsigned long event, void* data) override {
        if (event == vtkCommand::ErrorEvent) {
            failed = true;
            if (message.empty() && data) message = static_cast<const char*>(data);
        }
    }
    void watch(vtkObject* o) {
        o->AddObserver(vtkCommand::ErrorEvent, this);
        o->AddObserver(vtkCommand::WarningEvent, this);
    }
    /// The first message, trimmed to its text (VTK prefixes "ERROR: In file, line N ... : ").
    std::string text() const;
    bool failed = false;
    std::string message;
};

/// The mesh as vtkPolyData with the cell arrays and field data of scene_vtk.hpp.
vtkSmartPointer<vtkPolyData> to_polydata(const Mesh& m, const io::SceneDescription& d, const std::string& scene_name,
                                         int segments);

/// The name table entry of group g ("(root)" for group 0).
std::string group_name(const io::SceneDescription& d, std::uint32_t g);

/// The X display $DISPLAY (an Xlib Display*), or null if it cannot be opened; its default
/// screen's depth in bits (-1 for null); closing it (x_display.cpp: Xlib's macros stay out of
/// the files that include VTK).
void* x_open_display();
int x_display_depth(void* display);
void x_close_display(void* display);

/// Writes bytes to path atomically (temporary file in the same folder + rename).
void write_file_atomic(const std::string& path, const void* data, std::size_t size);

/// A unique temporary path next to `path` (".NAME.XXXXXX"), created empty (mkstemp) or as a
/// folder (mkdtemp); removed by the destructor unless released.
struct TempPath {
    std::string path;
    bool dir = false;
    TempPath(const std::string& target, bool as_dir);
    ~TempPath();
    TempPath(const TempPath&) = delete;
    TempPath& operator=(const TempPath&) = delete;
    void release() { path.clear(); }
};

}  // namespace ararat::vtk_detail
