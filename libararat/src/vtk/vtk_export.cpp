// `ararat export`: the scene as VTK PolyData (.vtp) or, with clones kept as instances, a
// multiblock dataset (.vtm); and reading such files back (see ararat/tools/scene_vtk.hpp).
#include <fcntl.h>
#include <unistd.h>
#include <vtkCompositeDataSet.h>
#include <vtkDataObjectTreeIterator.h>
#include <vtkIdList.h>
#include <vtkInformation.h>
#include <vtkMultiBlockDataSet.h>
#include <vtkPointData.h>
#include <vtkXMLMultiBlockDataReader.h>
#include <vtkXMLMultiBlockDataWriter.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <system_error>

#include "ararat/core/error.hpp"
#include "ararat/tools/scene_vtk.hpp"
#include "ararat/tools/scene_walk.hpp"
#include "vtk_util.hpp"

namespace fs = std::filesystem;

namespace ararat::vtk_detail {

std::string ErrorCatcher::text() const {
    std::string s = message;
    const auto p = s.find("): ");
    if (p != std::string::npos) s = s.substr(p + 3);
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    for (char& c : s)
        if (c == '\n') c = ' ';
    return s.empty() ? std::string("VTK reported an error") : s;
}

std::string group_name(const io::SceneDescription& d, std::uint32_t g) {
    if (g == 0) return "(root)";
    return g < d.groups.size() ? d.groups[g].name : std::string();
}

namespace {

template <class A, class V>
vtkSmartPointer<A> cell_array(const char* name, const std::vector<V>& v) {
    auto a = vtkSmartPointer<A>::New();
    a->SetName(name);
    a->SetNumberOfTuples(vtkIdType(v.size()));
    for (std::size_t i = 0; i < v.size(); ++i) a->SetValue(vtkIdType(i), v[i]);
    return a;
}

vtkSmartPointer<vtkStringArray> names(const char* name, const std::vector<std::string>& v) {
    auto a = vtkSmartPointer<vtkStringArray>::New();
    a->SetName(name);
    a->SetNumberOfValues(vtkIdType(v.size()));
    for (std::size_t i = 0; i < v.size(); ++i) a->SetValue(vtkIdType(i), v[i]);
    return a;
}

}  // namespace

vtkSmartPointer<vtkPolyData> to_polydata(const Mesh& m, const io::SceneDescription& d, const std::string& scene_name,
                                         int segments) {
    auto pd = vtkSmartPointer<vtkPolyData>::New();
    vtkNew<vtkDoubleArray> xyz;
    xyz->SetNumberOfComponents(3);
    xyz->SetNumberOfTuples(vtkIdType(m.points()));
    std::copy(m.xyz.begin(), m.xyz.end(), xyz->GetPointer(0));
    vtkNew<vtkPoints> pts;
    pts->SetData(xyz);
    pd->SetPoints(pts);
    vtkNew<vtkIdTypeArray> off, conn;
    off->SetNumberOfTuples(vtkIdType(m.offsets.size()));
    for (std::size_t i = 0; i < m.offsets.size(); ++i) off->SetValue(vtkIdType(i), vtkIdType(m.offsets[i]));
    conn->SetNumberOfTuples(vtkIdType(m.conn.size()));
    for (std::size_t i = 0; i < m.conn.size(); ++i) conn->SetValue(vtkIdType(i), vtkIdType(m.conn[i]));
    vtkNew<vtkCellArray> polys;
    polys->SetData(off, conn);
    pd->SetPolys(polys);
    vtkCellData* cd = pd->GetCellData();
    cd->AddArray(cell_array<vtkTypeInt32Array>("material", m.material));
    cd->AddArray(cell_array<vtkTypeInt32Array>("group", m.group));
    cd->AddArray(cell_array<vtkTypeInt32Array>("primitive", m.primitive));
    cd->AddArray(cell_array<vtkTypeInt32Array>("prototype", m.prototype));
    cd->AddArray(cell_array<vtkTypeInt64Array>("instance", m.instance));
    cd->SetActiveScalars("material");
    std::vector<std::string> mats, groups, prims(kPrimNames, kPrimNames + kPrimCodes);
    for (const auto& x : d.materials) mats.push_back(x.name);
    for (std::uint32_t g = 0; g < d.groups.size(); ++g) groups.push_back(group_name(d, g));
    vtkFieldData* fd = pd->GetFieldData();
    fd->AddArray(names("material_names", mats));
    fd->AddArray(names("group_names", groups));
    fd->AddArray(names("primitive_names", prims));
    fd->AddArray(names("scene", {scene_name}));
    vtkNew<vtkTypeInt32Array> seg;
    seg->SetName("segments");
    seg->InsertNextValue(segments);
    fd->AddArray(seg);
    return pd;
}

TempPath::TempPath(const std::string& target, bool as_dir) : dir(as_dir) {
    const fs::path t(target);
    const fs::path parent = t.has_parent_path() ? t.parent_path() : fs::path(".");
    std::string tmpl = (parent / ("." + t.filename().string() + ".XXXXXX")).string();
    if (as_dir) {
        if (!mkdtemp(tmpl.data()))
            throw IoError(target, 0, std::string("cannot create a temporary folder next to it: ") + std::strerror(errno));
        path = tmpl;
        return;
    }
    // not mkstemp: its 0600 would become the output's mode; 0666 minus the umask, as for any file
    std::random_device rd;
    const std::string stem = tmpl.substr(0, tmpl.size() - 6);
    for (int attempt = 0; attempt < 100; ++attempt) {
        char suffix[8];
        std::snprintf(suffix, sizeof suffix, "%06x", unsigned(rd()) & 0xffffffu);
        const std::string p = stem + suffix;
        const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) {
            ::close(fd);
            path = p;
            return;
        }
        if (errno != EEXIST)
            throw IoError(target, 0, std::string("cannot create a temporary file next to it: ") + std::strerror(errno));
    }
    throw IoError(target, 0, "cannot find a free temporary file name next to it");
}

TempPath::~TempPath() {
    if (path.empty()) return;
    std::error_code ec;
    if (dir) fs::remove_all(path, ec);
    else fs::remove(path, ec);
}

void write_file_atomic(const std::string& path, const void* data, std::size_t size) {
    TempPath tmp(path, false);
    {
        std::ofstream out(tmp.path, std::ios::binary | std::ios::trunc);
        out.write(static_cast<const char*>(data), std::streamsize(size));
        out.flush();
        if (!out) throw IoError(path, 0, "write failed (disk full?)");
    }
    std::error_code ec;
    fs::rename(tmp.path, path, ec);
    if (ec) throw IoError(path, 0, "cannot move the file into place: " + ec.message());
    tmp.release();
}

}  // namespace ararat::vtk_detail

namespace ararat::tools {

using namespace vtk_detail;

namespace {

bool ends_with(const std::string& s, const std::string& e) {
    return s.size() >= e.size() && std::equal(e.rbegin(), e.rend(), s.rbegin(), [](char a, char b) {
               return std::tolower(static_cast<unsigned char>(a)) == b;
           });
}

std::string scene_name(const io::SceneDescription& d) { return d.files.empty() ? std::string() : d.files[0]; }

void write_vtp(vtkPolyData* pd, const std::string& path) {
    TempPath tmp(path, false);
    vtkNew<vtkXMLPolyDataWriter> w;
    vtkNew<ErrorCatcher> err;
    err->watch(w);
    w->SetInputData(pd);
    w->SetFileName(tmp.path.c_str());
    w->SetDataModeToAppended();
    w->EncodeAppendedDataOff();
    w->SetCompressorTypeToZLib();
    if (!w->Write() || err->failed) throw IoError(path, 0, "cannot write the VTK file: " + err->text());
    std::error_code ec;
    fs::rename(tmp.path, path, ec);
    if (ec) throw IoError(path, 0, "cannot move the file into place: " + ec.message());
    tmp.release();
}

}  // namespace

VtkExportSummary export_scene_vtk(const io::SceneDescription& d, const std::string& path, const VtkExportOptions& o) {
    const bool keep = o.instances == VtkInstances::keep;
    if (keep && !ends_with(path, ".vtm"))
        throw Error(path, 0, "--instances keep writes a multiblock dataset: the file name must end in .vtm");
    if (!keep && !ends_with(path, ".vtp")) throw Error(path, 0, "the file name must end in .vtp (VTK XML PolyData)");
    const GroupIndex ix(d);
    MeshBuilder mb(d, ix, o.segments, o.load_dem);
    VtkExportSummary s;
    const std::string name = scene_name(d);

    if (!keep) {
        Mesh m;
        for_each_rendered_group(d, ix, [&](const GroupVisit& v) {
            s.instances = std::max(s.instances, v.instance);
            const std::int32_t proto = v.prototype == kNone ? -1 : std::int32_t(v.prototype);
            mb.add_group(m, v.group, v.to_world, proto, std::int64_t(v.instance));
            mb.note_planes(v.group, v.to_world, proto, std::int64_t(v.instance));
        });
        mb.add_planes(m, {});
        mb.finish_notes();
        s.points = m.points();
        s.cells = m.cells();
        write_vtp(to_polydata(m, d, name, o.segments), path);
        s.files.push_back(path);
        s.notes = mb.notes();
        if (m.cells() == 0) s.notes.push_back("nothing is rendered: the file has no cells");
        return s;
    }

    // keep: world block, prototypes in their own frames, an instance table
    struct Inst {
        std::uint32_t proto;
        std::uint64_t id;
        Transform T;
    };
    std::vector<Inst> insts;
    std::vector<std::uint32_t> protos;  // in order of first use
    std::map<std::uint32_t, std::size_t> proto_slot;
    std::uint64_t last = 0;
    for_each_rendered_group(d, ix, [&](const GroupVisit& v) {
        const std::int32_t proto = v.prototype == kNone ? -1 : std::int32_t(v.prototype);
        mb.note_planes(v.group, v.to_world, proto, std::int64_t(v.instance));
        if (v.instance == 0 || v.instance == last) return;
        last = v.instance;
        insts.push_back({v.prototype, v.instance, v.instance_to_world});
        if (proto_slot.emplace(v.prototype, protos.size()).second) protos.push_back(v.prototype);
    });
    std::sort(insts.begin(), insts.end(), [](const Inst& a, const Inst& b) { return a.id < b.id; });
    s.instances = insts.size();  // all clone instances rendered, listed or not
    Mesh world;
    if (!d.groups.empty() && !d.groups[0].is_definition)
        walk_group_tree(
            d, ix, 0, d.groups[0].transform, [&](std::uint32_t g, const Transform& T) { mb.add_group(world, g, T, -1, 0); },
            [](std::uint32_t, const Transform&) {});
    std::vector<Mesh> pm(protos.size());
    for (std::size_t k = 0; k < protos.size(); ++k)
        walk_group_tree(
            d, ix, protos[k], Transform::identity(),
            [&](std::uint32_t g, const Transform& T) { mb.add_group(pm[k], g, T, std::int32_t(protos[k]), 0); },
            [](std::uint32_t, const Transform&) {});
    // prototypes without cells of their own (groups that hold only clones) are not written,
    // nor their instances: the clones inside them are instances of their own
    {
        std::vector<std::uint32_t> kept;
        std::vector<Mesh> kept_mesh;
        for (std::size_t k = 0; k < protos.size(); ++k)
            if (pm[k].cells()) {
                kept.push_back(protos[k]);
                kept_mesh.push_back(std::move(pm[k]));
            }
        protos = std::move(kept);
        pm = std::move(kept_mesh);
        proto_slot.clear();
        for (std::size_t k = 0; k < protos.size(); ++k) proto_slot[protos[k]] = k;
        std::erase_if(insts, [&](const Inst& in) { return !proto_slot.count(in.proto); });
    }
    Bbox3<double> all = world.box;
    for (const Inst& in : insts) all.extend(in.T.apply_box(pm[proto_slot[in.proto]].box));
    mb.add_planes(world, all);
    mb.finish_notes();

    vtkNew<vtkMultiBlockDataSet> mbds;
    mbds->SetNumberOfBlocks(unsigned(2 + protos.size()));
    auto wpd = to_polydata(world, d, name, o.segments);
    mbds->SetBlock(0, wpd);
    mbds->GetMetaData(0u)->Set(vtkCompositeDataSet::NAME(), "world");
    // instances: a vertex per instance at its translation
    auto ipd = vtkSmartPointer<vtkPolyData>::New();
    {
        vtkNew<vtkPoints> pts;
        pts->SetDataTypeToDouble();
        vtkNew<vtkCellArray> verts;
        vtkNew<vtkTypeInt32Array> proto;
        proto->SetName("prototype");
        vtkNew<vtkTypeInt64Array> id;
        id->SetName("instance");
        vtkNew<vtkDoubleArray> tr;
        tr->SetName("transform");
        tr->SetNumberOfComponents(9);
        for (const Inst& in : insts) {
            const vtkIdType p = pts->InsertNextPoint(in.T.t.x, in.T.t.y, in.T.t.z);
            verts->InsertNextCell(1, &p);
            proto->InsertNextValue(std::int32_t(in.proto));
            id->InsertNextValue(std::int64_t(in.id));
            double t9[9];
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 3; ++j) t9[i + 3 * j] = in.T.m[std::size_t(3 * i + j)];  // column-major
            tr->InsertNextTuple(t9);
        }
        ipd->SetPoints(pts);
        ipd->SetVerts(verts);
        ipd->GetPointData()->AddArray(proto);
        ipd->GetPointData()->AddArray(id);
        ipd->GetPointData()->AddArray(tr);
        ipd->GetPointData()->SetActiveTensors("transform");
        std::vector<std::string> groups;
        for (std::uint32_t g = 0; g < d.groups.size(); ++g) groups.push_back(group_name(d, g));
        ipd->GetFieldData()->AddArray(names("group_names", groups));
    }
    mbds->SetBlock(1, ipd);
    mbds->GetMetaData(1u)->Set(vtkCompositeDataSet::NAME(), "instances");
    s.listed_instances = insts.size();
    s.points = world.points() + insts.size();
    s.cells = world.cells() + insts.size();
    for (std::size_t k = 0; k < protos.size(); ++k) {
        auto ppd = to_polydata(pm[k], d, name, o.segments);
        mbds->SetBlock(unsigned(2 + k), ppd);
        const std::string bn = "prototype " + group_name(d, protos[k]);
        mbds->GetMetaData(unsigned(2 + k))->Set(vtkCompositeDataSet::NAME(), bn.c_str());
        s.points += pm[k].points();
        s.cells += pm[k].cells();
    }
    s.prototypes = protos.size();

    // write into a temporary folder next to the target, then move the pieces' folder and the .vtm
    const fs::path target(path);
    const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
    const std::string stem = target.stem().string();
    const fs::path final_dir = parent / stem;
    std::error_code ec;
    if (fs::exists(final_dir, ec)) {
        if (!fs::is_directory(final_dir, ec))
            throw IoError(path, 0, "'" + final_dir.string() + "' exists and is not a folder (the blocks go there)");
        for (const auto& e : fs::directory_iterator(final_dir, ec)) {
            const std::string f = e.path().filename().string();
            if (!(e.is_regular_file() && f.rfind(stem + "_", 0) == 0 && ends_with(f, ".vtp")))
                throw IoError(path, 0, "'" + final_dir.string() + "' holds other files than an earlier export's blocks ('" + f +
                                           "'): remove it or choose another name");
        }
    }
    TempPath tmp(path, true);
    const fs::path tmp_vtm = fs::path(tmp.path) / target.filename();
    {
        vtkNew<vtkXMLMultiBlockDataWriter> w;
        vtkNew<ErrorCatcher> err;
        err->watch(w);
        w->SetInputData(mbds);
        w->SetFileName(tmp_vtm.string().c_str());
        w->SetDataModeToAppended();
        w->EncodeAppendedDataOff();
        w->SetCompressorTypeToZLib();
        if (!w->Write() || err->failed) throw IoError(path, 0, "cannot write the VTK multiblock file: " + err->text());
    }
    const fs::path tmp_dir = fs::path(tmp.path) / stem;
    std::vector<std::string> pieces;
    if (fs::is_directory(tmp_dir, ec))
        for (const auto& e : fs::directory_iterator(tmp_dir, ec)) pieces.push_back(e.path().filename().string());
    std::sort(pieces.begin(), pieces.end());
    if (fs::exists(final_dir, ec)) {
        fs::rename(final_dir, fs::path(tmp.path) / ".old", ec);
        if (ec) throw IoError(path, 0, "cannot move the earlier '" + final_dir.string() + "' aside: " + ec.message());
    }
    if (fs::is_directory(tmp_dir, ec)) {
        fs::rename(tmp_dir, final_dir, ec);
        if (ec) throw IoError(path, 0, "cannot move the blocks' folder into place: " + ec.message());
    }
    fs::rename(tmp_vtm, target, ec);
    if (ec) throw IoError(path, 0, "cannot move the file into place: " + ec.message());
    s.files.push_back(path);
    for (const auto& p : pieces) s.files.push_back((final_dir / p).string());
    s.notes = mb.notes();
    return s;
}

namespace {

VtkBlockSummary summarise(vtkPolyData* pd, const std::string& name) {
    VtkBlockSummary b;
    b.name = name;
    if (!pd) return b;
    b.points = std::uint64_t(pd->GetNumberOfPoints());
    b.cells = std::uint64_t(pd->GetNumberOfCells());
    auto list = [](vtkFieldData* f, std::vector<std::string>& out) {
        for (int i = 0; i < f->GetNumberOfArrays(); ++i)
            if (const char* n = f->GetAbstractArray(i)->GetName()) out.push_back(n);
    };
    list(pd->GetCellData(), b.cell_arrays);
    list(pd->GetPointData(), b.point_arrays);
    list(pd->GetFieldData(), b.field_arrays);
    auto ints = [&](const char* n, std::vector<std::int32_t>& out) {
        if (vtkDataArray* a = pd->GetCellData()->GetArray(n))
            for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i) out.push_back(std::int32_t(a->GetTuple1(i)));
    };
    ints("material", b.material);
    ints("group", b.group);
    ints("primitive", b.primitive);
    ints("prototype", b.prototype);
    if (vtkDataArray* a = pd->GetCellData()->GetArray("instance"))
        for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i) b.instance.push_back(std::int64_t(a->GetTuple1(i)));
    auto strs = [&](const char* n, std::vector<std::string>& out) {
        if (auto* a = vtkStringArray::SafeDownCast(pd->GetFieldData()->GetAbstractArray(n)))
            for (vtkIdType i = 0; i < a->GetNumberOfValues(); ++i) out.push_back(a->GetValue(i));
    };
    strs("material_names", b.material_names);
    strs("group_names", b.group_names);
    strs("primitive_names", b.primitive_names);
    if (b.points) {
        double bb[6];
        pd->GetBounds(bb);
        std::copy(bb, bb + 6, b.bounds.begin());
    }
    for (vtkIdType i = 0; i < pd->GetNumberOfPoints(); ++i) {
        double p[3];
        pd->GetPoint(i, p);
        b.point_coords.insert(b.point_coords.end(), p, p + 3);
    }
    if (vtkDataArray* a = pd->GetPointData()->GetArray("prototype"))
        for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i) b.instance_prototype.push_back(std::int32_t(a->GetTuple1(i)));
    if (vtkDataArray* a = pd->GetPointData()->GetArray("instance"))
        for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i) b.instance_id.push_back(std::int64_t(a->GetTuple1(i)));
    if (vtkDataArray* t = pd->GetPointData()->GetArray("transform"))
        for (vtkIdType i = 0; i < t->GetNumberOfTuples(); ++i)
            for (int c = 0; c < t->GetNumberOfComponents(); ++c) b.transforms.push_back(t->GetComponent(i, c));
    vtkNew<vtkIdList> ids;
    for (vtkIdType c = 0; c < pd->GetNumberOfCells(); ++c) {
        pd->GetCellPoints(c, ids);
        const vtkIdType n = ids->GetNumberOfIds();
        b.cell_sizes.push_back(std::uint64_t(n));
        for (vtkIdType k = 0; k < n; ++k) b.connectivity.push_back(std::int64_t(ids->GetId(k)));
        if (n < 3) continue;
        double p0[3], p1[3], p2[3];
        pd->GetPoint(ids->GetId(0), p0);
        for (vtkIdType k = 1; k + 1 < n; ++k) {
            pd->GetPoint(ids->GetId(k), p1);
            pd->GetPoint(ids->GetId(k + 1), p2);
            const Vec3d a{p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]}, e{p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
            b.area += 0.5 * length(cross(a, e));
        }
    }
    return b;
}

}  // namespace

std::vector<VtkBlockSummary> read_vtk_summary(const std::string& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw IoError(path, 0, "no such file");
    std::vector<VtkBlockSummary> out;
    vtkNew<ErrorCatcher> err;
    if (ends_with(path, ".vtm")) {
        vtkNew<vtkXMLMultiBlockDataReader> r;
        err->watch(r);
        r->SetFileName(path.c_str());
        r->Update();
        auto* mb = vtkMultiBlockDataSet::SafeDownCast(r->GetOutputDataObject(0));
        if (err->failed || !mb) throw IoError(path, 0, "VTK cannot read it as a multiblock dataset: " + err->text());
        for (unsigned k = 0; k < mb->GetNumberOfBlocks(); ++k) {
            const char* n = mb->HasMetaData(k) ? mb->GetMetaData(k)->Get(vtkCompositeDataSet::NAME()) : nullptr;
            out.push_back(summarise(vtkPolyData::SafeDownCast(mb->GetBlock(k)), n ? n : ""));
        }
        return out;
    }
    vtkNew<vtkXMLPolyDataReader> r;
    err->watch(r);
    if (!r->CanReadFile(path.c_str())) throw IoError(path, 0, "VTK cannot read it as XML PolyData");
    r->SetFileName(path.c_str());
    r->Update();
    if (err->failed) throw IoError(path, 0, "VTK cannot read it: " + err->text());
    out.push_back(summarise(r->GetOutput(), ""));
    return out;
}

}  // namespace ararat::tools
