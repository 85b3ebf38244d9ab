#include "formats/gltf.h"

// The Debian package ships tinygltf as a shared library: no TINYGLTF_IMPLEMENTATION here.
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <climits>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "formats/atomic_output.h"
#include "lib/core/error.h"

namespace isotet::formats {

namespace {

// Images are irrelevant to a surface: accept them without decoding.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                void*) {
  return true;
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

// A checked view of an accessor's elements inside its buffer.
struct AccessorView {
  const unsigned char* data = nullptr;  // first element
  std::size_t stride = 0;               // bytes between elements
  std::size_t count = 0;
  int component_type = 0;
};

AccessorView view_accessor(const tinygltf::Model& model, int index, int expected_type, const std::string& where) {
  if (index < 0 || std::size_t(index) >= model.accessors.size())
    throw FormatError(where + ": accessor " + std::to_string(index) + " does not exist");
  const tinygltf::Accessor& accessor = model.accessors[index];
  const std::string what = where + ": accessor " + std::to_string(index);
  if (accessor.type != expected_type)
    throw FormatError(what + " has the wrong type (expected " +
                      (expected_type == TINYGLTF_TYPE_VEC3 ? std::string("VEC3") : std::string("SCALAR")) + ")");
  if (accessor.sparse.isSparse) throw FormatError(what + " is sparse, which isotet does not read");
  if (accessor.bufferView < 0 || std::size_t(accessor.bufferView) >= model.bufferViews.size())
    throw FormatError(what + " has no valid bufferView");
  const tinygltf::BufferView& view = model.bufferViews[accessor.bufferView];
  if (view.buffer < 0 || std::size_t(view.buffer) >= model.buffers.size())
    throw FormatError(what + ": bufferView " + std::to_string(accessor.bufferView) + " has no valid buffer");
  const std::vector<unsigned char>& buffer = model.buffers[view.buffer].data;
  const int component_size = tinygltf::GetComponentSizeInBytes(std::uint32_t(accessor.componentType));
  const int components = tinygltf::GetNumComponentsInType(std::uint32_t(accessor.type));
  if (component_size <= 0 || components <= 0) throw FormatError(what + " has an unknown component type");
  const int stride = accessor.ByteStride(view);
  if (stride <= 0) throw FormatError(what + " has an invalid byteStride");
  const std::size_t element = std::size_t(component_size) * std::size_t(components);
  // Everything the accessor touches must lie inside its bufferView, and the view inside the buffer.
  const double view_end = double(view.byteOffset) + double(view.byteLength);
  const double touched =
      accessor.count == 0 ? 0.0 : double(accessor.byteOffset) + double(stride) * double(accessor.count - 1) + double(element);
  if (view_end > double(buffer.size()) || touched > double(view.byteLength))
    throw FormatError(what + " reaches past the end of its buffer (" + std::to_string(accessor.count) +
                      " elements from offset " + std::to_string(view.byteOffset + accessor.byteOffset) + ", buffer of " +
                      std::to_string(buffer.size()) + " bytes)");
  AccessorView out;
  out.data = buffer.data() + view.byteOffset + accessor.byteOffset;
  out.stride = std::size_t(stride);
  out.count = accessor.count;
  out.component_type = accessor.componentType;
  return out;
}

std::uint32_t read_index(const AccessorView& view, std::size_t i) {
  const unsigned char* p = view.data + i * view.stride;
  switch (view.component_type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return *p;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

// Local transform of a node: its matrix (column-major), or translation * rotation * scale.
Eigen::Affine3d local_transform(const tinygltf::Node& node, const std::string& where) {
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.matrix.size() == 16) {
    Eigen::Matrix4d m;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[std::size_t(4 * c + r)];
    t.matrix() = m;
    return t;
  }
  if (!node.matrix.empty()) throw FormatError(where + ": matrix must have 16 values");
  if (node.translation.size() == 3) t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4)  // glTF quaternions are (x, y, z, w)
    t.rotate(Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized());
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t;
}

class SurfaceCollector {
 public:
  SurfaceCollector(const tinygltf::Model& model, const std::string& name) : model_(model), name_(name) {}

  void visit(int node_index, const Eigen::Affine3d& parent, std::size_t depth) {
    if (node_index < 0 || std::size_t(node_index) >= model_.nodes.size())
      throw FormatError(name_ + ": node " + std::to_string(node_index) + " does not exist");
    if (depth > model_.nodes.size())
      throw FormatError(name_ + ": the node hierarchy has a cycle (through node " + std::to_string(node_index) + ")");
    const tinygltf::Node& node = model_.nodes[node_index];
    const Eigen::Affine3d global = parent * local_transform(node, name_ + ": node " + std::to_string(node_index));
    if (node.mesh >= 0) add_mesh(node.mesh, global);
    for (int child : node.children) visit(child, global, depth + 1);
  }

  TriMesh take() { return std::move(mesh_); }

 private:
  void add_mesh(int mesh_index, const Eigen::Affine3d& transform) {
    if (std::size_t(mesh_index) >= model_.meshes.size())
      throw FormatError(name_ + ": mesh " + std::to_string(mesh_index) + " does not exist");
    const tinygltf::Mesh& mesh = model_.meshes[mesh_index];
    for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
      const tinygltf::Primitive& primitive = mesh.primitives[p];
      if (primitive.mode != -1 && primitive.mode != TINYGLTF_MODE_TRIANGLES) continue;
      const std::string where = name_ + ": mesh " + std::to_string(mesh_index) + " primitive " + std::to_string(p);
      const auto position = primitive.attributes.find("POSITION");
      if (position == primitive.attributes.end()) throw FormatError(where + " has no POSITION attribute");
      const AccessorView points = view_accessor(model_, position->second, TINYGLTF_TYPE_VEC3, where);
      if (points.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT)
        throw FormatError(where + ": POSITION must be float (quantized positions are not read)");
      const std::size_t base = mesh_.vertices.size();
      if (base + points.count > std::size_t(INT_MAX)) throw FormatError(where + ": too many vertices for isotet");
      for (std::size_t i = 0; i < points.count; ++i) {
        float xyz[3];
        std::memcpy(xyz, points.data + i * points.stride, sizeof xyz);
        mesh_.vertices.push_back(transform * Eigen::Vector3d(xyz[0], xyz[1], xyz[2]));
      }
      std::size_t corner_count = points.count;
      AccessorView indices;
      const bool indexed = primitive.indices >= 0;
      if (indexed) {
        indices = view_accessor(model_, primitive.indices, TINYGLTF_TYPE_SCALAR, where);
        if (indices.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
            indices.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            indices.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
          throw FormatError(where + ": indices must be unsigned byte, short or int");
        corner_count = indices.count;
      }
      if (corner_count % 3 != 0)
        throw FormatError(where + ": " + std::to_string(corner_count) + " corners, not a multiple of 3");
      for (std::size_t c = 0; c < corner_count; c += 3) {
        std::array<int, 3> t{};
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t i = indexed ? read_index(indices, c + std::size_t(k)) : std::uint32_t(c + std::size_t(k));
          if (i >= points.count)
            throw FormatError(where + ": index " + std::to_string(c + std::size_t(k)) + " refers to vertex " +
                              std::to_string(i) + ", outside 0.." + std::to_string(points.count) + "-1");
          t[k] = int(base + i);
        }
        if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) mesh_.triangles.push_back(t);
      }
    }
  }

  const tinygltf::Model& model_;
  const std::string& name_;
  TriMesh mesh_;
};

std::vector<int> root_nodes(const tinygltf::Model& model) {
  std::vector<char> is_child(model.nodes.size(), 0);
  for (const tinygltf::Node& node : model.nodes)
    for (int child : node.children)
      if (child >= 0 && std::size_t(child) < model.nodes.size()) is_child[std::size_t(child)] = 1;
  std::vector<int> roots;
  for (std::size_t n = 0; n < model.nodes.size(); ++n)
    if (!is_child[n]) roots.push_back(int(n));
  return roots;
}

// Unit normal per vertex: the sum of incident triangles' (b-a)x(c-a), i.e. area-weighted.
std::vector<Eigen::Vector3f> vertex_normals(const TriMesh& surface) {
  std::vector<Eigen::Vector3d> sum(surface.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : surface.triangles) {
    const Eigen::Vector3d n =
        (surface.vertices[t[1]] - surface.vertices[t[0]]).cross(surface.vertices[t[2]] - surface.vertices[t[0]]);
    for (int v : t) sum[v] += n;
  }
  std::vector<Eigen::Vector3f> normals(sum.size());
  for (std::size_t v = 0; v < sum.size(); ++v) {
    const double length = sum[v].norm();
    normals[v] = length > 0 ? (sum[v] / length).cast<float>() : Eigen::Vector3f(0, 0, 1);
  }
  return normals;
}

template <typename T>
void append_bytes(std::vector<unsigned char>& buffer, const T* data, std::size_t count) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(data);
  buffer.insert(buffer.end(), bytes, bytes + count * sizeof(T));
}

}  // namespace

TriMesh read_gltf(const InputFile& input) {
  const std::string& name = input.name;
  const std::string& bytes = input.bytes;
  if (bytes.empty()) throw FormatError(name + ": file is empty");
  if (bytes.size() >= std::size_t(UINT_MAX)) throw FormatError(name + ": larger than tinygltf reads (4 GiB)");
  std::string base_dir;
  if (!input.from_stdin()) {
    const auto slash = input.path.find_last_of('/');
    base_dir = slash == std::string::npos ? "." : input.path.substr(0, slash);
  }
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  tinygltf::Model model;
  std::string error, warning;  // warnings are ignored
  bool ok = false;
  try {
    if (bytes.compare(0, 4, "glTF") == 0)
      ok = loader.LoadBinaryFromMemory(&model, &error, &warning, reinterpret_cast<const unsigned char*>(bytes.data()),
                                       unsigned(bytes.size()), base_dir);
    else
      ok = loader.LoadASCIIFromString(&model, &error, &warning, bytes.data(), unsigned(bytes.size()), base_dir);
  } catch (const std::bad_alloc&) {
    throw ResourceError(name + ": out of memory while reading glTF");
  } catch (const std::exception& e) {  // nlohmann::json may throw on malformed JSON
    throw FormatError(name + ": " + e.what());
  }
  if (!ok) throw FormatError(name + ": " + (error.empty() ? std::string("tinygltf could not read it") : trimmed(error)));

  SurfaceCollector collector(model, name);
  const Eigen::Affine3d identity = Eigen::Affine3d::Identity();
  if (!model.scenes.empty()) {
    const int scene = model.defaultScene >= 0 ? model.defaultScene : 0;
    if (std::size_t(scene) >= model.scenes.size())
      throw FormatError(name + ": the default scene " + std::to_string(scene) + " does not exist");
    for (int node : model.scenes[std::size_t(scene)].nodes) collector.visit(node, identity, 0);
  } else {
    for (int node : root_nodes(model)) collector.visit(node, identity, 0);
  }
  TriMesh mesh = collector.take();
  mesh.validate(name);
  return mesh;
}

namespace {

// Appends one part (its views, accessors, mesh and node) to `model`'s single buffer.
void add_gltf_part(tinygltf::Model& model, const std::string& shown, const TriMesh& surface, const std::string& mesh_name,
                   const std::string& node_name) {
  surface.validate(shown);
  if (surface.vertices.empty() || surface.triangles.empty())
    throw InputError(shown + ": cannot write an empty surface as glTF (accessors need at least one element)");
  if (surface.vertices.size() > std::size_t(UINT32_MAX / 12) || surface.triangles.size() > std::size_t(UINT32_MAX / 12))
    throw InputError(shown + ": the surface is too large for a glTF buffer");

  // Positions, normals, indices (every part a multiple of 4 bytes).
  std::vector<float> positions;
  positions.reserve(3 * surface.vertices.size());
  std::vector<double> lo(3, std::numeric_limits<double>::infinity()), hi(3, -std::numeric_limits<double>::infinity());
  for (const Eigen::Vector3d& v : surface.vertices)
    for (int a = 0; a < 3; ++a) {
      const float f = float(v[a]);
      positions.push_back(f);
      lo[a] = std::min(lo[a], double(f));
      hi[a] = std::max(hi[a], double(f));
    }
  const std::vector<Eigen::Vector3f> normals = vertex_normals(surface);
  std::vector<std::uint32_t> indices;
  indices.reserve(3 * surface.triangles.size());
  for (const auto& t : surface.triangles)
    for (int v : t) indices.push_back(std::uint32_t(v));

  if (model.buffers.empty()) model.buffers.emplace_back();
  std::vector<unsigned char>& data = model.buffers[0].data;
  const std::size_t start = data.size();
  if (double(start) + 24.0 * double(surface.vertices.size()) + 4.0 * double(indices.size()) > double(UINT32_MAX))
    throw InputError(shown + ": the surfaces are too large for a glTF buffer");
  append_bytes(data, positions.data(), positions.size());
  for (const Eigen::Vector3f& n : normals) append_bytes(data, n.data(), 3);
  append_bytes(data, indices.data(), indices.size());

  const std::size_t vertex_bytes = 12 * surface.vertices.size();
  auto add_view = [&](std::size_t offset, std::size_t length, int target) {
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = offset;
    view.byteLength = length;
    view.target = target;
    model.bufferViews.push_back(view);
    return int(model.bufferViews.size()) - 1;
  };
  const int position_view = add_view(start, vertex_bytes, TINYGLTF_TARGET_ARRAY_BUFFER);
  const int normal_view = add_view(start + vertex_bytes, vertex_bytes, TINYGLTF_TARGET_ARRAY_BUFFER);
  const int index_view = add_view(start + 2 * vertex_bytes, 4 * indices.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);

  auto add_accessor = [&](int view, int component_type, int type, std::size_t count) {
    tinygltf::Accessor accessor;
    accessor.bufferView = view;
    accessor.byteOffset = 0;
    accessor.componentType = component_type;
    accessor.type = type;
    accessor.count = count;
    model.accessors.push_back(accessor);
    return int(model.accessors.size()) - 1;
  };
  const int position_accessor = add_accessor(position_view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, surface.vertices.size());
  model.accessors[std::size_t(position_accessor)].minValues = lo;
  model.accessors[std::size_t(position_accessor)].maxValues = hi;
  const int normal_accessor = add_accessor(normal_view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, surface.vertices.size());
  const int index_accessor = add_accessor(index_view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, indices.size());

  tinygltf::Primitive primitive;
  primitive.attributes["POSITION"] = position_accessor;
  primitive.attributes["NORMAL"] = normal_accessor;
  primitive.indices = index_accessor;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.name = mesh_name;
  mesh.primitives.push_back(primitive);
  model.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = int(model.meshes.size()) - 1;
  node.name = node_name;
  model.nodes.push_back(node);
  if (model.scenes.empty()) model.scenes.emplace_back();
  model.scenes[0].nodes.push_back(int(model.nodes.size()) - 1);
}

void write_gltf_model(const std::string& path, tinygltf::Model& model, bool binary);

}  // namespace

void write_gltf(const std::string& path, const TriMesh& surface, bool binary) {
  tinygltf::Model model;
  add_gltf_part(model, path == "-" ? "stdout" : path, surface, "surface", "");
  write_gltf_model(path, model, binary);
}

void write_gltf(const std::string& path, const std::vector<NamedSurface>& parts, bool binary) {
  const std::string shown = path == "-" ? "stdout" : path;
  if (parts.empty()) throw InputError(shown + ": no surface to write as glTF");
  tinygltf::Model model;
  for (const NamedSurface& part : parts) add_gltf_part(model, shown + " (" + part.name + ")", part.surface, part.name, part.name);
  write_gltf_model(path, model, binary);
}

namespace {

void write_gltf_model(const std::string& path, tinygltf::Model& model, bool binary) {
  const std::string shown = path == "-" ? "stdout" : path;
  model.defaultScene = 0;
  model.asset.version = "2.0";
  model.asset.generator = "isotet";

  AtomicOutput out(path);
  tinygltf::TinyGLTF writer;
  bool ok = false;
  try {
    ok = writer.WriteGltfSceneToStream(&model, out.stream(), /*prettyPrint=*/!binary, /*writeBinary=*/binary);
  } catch (const std::exception& e) {
    throw IoError(shown + ": write failed: " + e.what());
  }
  if (!ok) throw IoError(shown + ": write failed (tinygltf could not write the " + (binary ? "GLB" : "glTF") + ")");
  out.commit();
}

}  // namespace

}  // namespace isotet::formats
