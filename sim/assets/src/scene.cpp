#include "datnav/assets/scene.h"

#include <cassert>

namespace datnav {

std::size_t Model::triangle_count() const {
  std::size_t n = 0;
  for (const auto& part : parts) n += part.triangle_count();
  return n;
}

const TargetSet& Scene::targets() const {
  if (const TargetSet* set = find_target_set(target_set)) return *set;
  return target_set_of_room_type(room_type.value_or(""));
}

std::size_t Scene::triangle_count() const {
  std::size_t n = 0;
  for (const auto& piece : architecture) n += models[piece.model].triangle_count();
  for (const auto& object : objects) n += models[object.model].triangle_count();
  return n;
}

int Scene::find_object(const std::string& id) const {
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

namespace {
Eigen::AlignedBox3f transformed_bounds(const Model& model, const Eigen::Affine3f& transform) {
  Eigen::AlignedBox3f box;
  for (const auto& part : model.parts) {
    for (const auto& p : part.positions) box.extend(transform * p);
  }
  return box;
}
}  // namespace

void Scene::compute_bounds() {
  bounds.setEmpty();
  for (const auto& piece : architecture) {
    bounds.extend(transformed_bounds(models[piece.model], piece.transform));
  }
  for (auto& object : objects) {
    object.world_bounds = transformed_bounds(models[object.model], object.transform);
    bounds.extend(object.world_bounds);
  }
}

int add_model(Scene& scene, Model model, std::vector<Material> materials,
              std::vector<Texture> textures) {
  const int texture_offset = static_cast<int>(scene.textures.size());
  const int material_offset = static_cast<int>(scene.materials.size());
  for (auto& texture : textures) scene.textures.push_back(std::move(texture));
  for (auto& material : materials) {
    if (material.texture >= 0) material.texture += texture_offset;
    scene.materials.push_back(std::move(material));
  }
  for (auto& part : model.parts) {
    if (part.material >= 0) part.material += material_offset;
  }
  scene.models.push_back(std::move(model));
  return static_cast<int>(scene.models.size()) - 1;
}

Model make_box_model(const Eigen::Vector3f& size, const Eigen::Vector3f& centre, int material,
                     const std::string& source) {
  assert(size.minCoeff() > 0);
  Model model;
  model.source = source;
  MeshPart part;
  part.material = material;
  const Eigen::Vector3f h = size / 2;
  // Each face: normal axis, sign; four corners counter-clockwise seen from outside.
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      const int u = (axis + 1) % 3;
      const int v = (axis + 2) % 3;
      Eigen::Vector3f normal = Eigen::Vector3f::Zero();
      normal[axis] = static_cast<float>(sign);
      const auto base = static_cast<std::uint32_t>(part.positions.size());
      const float us[4] = {-1, 1, 1, -1};
      const float vs[4] = {-1, -1, 1, 1};
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector3f p;
        p[axis] = sign * h[axis];
        p[u] = us[k] * h[u];
        p[v] = vs[k] * h[v];
        part.positions.push_back(centre + p);
        part.normals.push_back(normal);
        part.uvs.emplace_back((us[k] + 1) / 2, (vs[k] + 1) / 2);
      }
      // (u, v, axis) is right-handed, so u-then-v order faces +axis.
      if (sign > 0) {
        part.indices.insert(part.indices.end(),
                            {base, base + 1, base + 2, base, base + 2, base + 3});
      } else {
        part.indices.insert(part.indices.end(),
                            {base, base + 2, base + 1, base, base + 3, base + 2});
      }
    }
  }
  model.parts.push_back(std::move(part));
  for (const auto& p : model.parts[0].positions) model.bounds.extend(p);
  return model;
}

}  // namespace datnav
