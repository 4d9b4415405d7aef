#include "harness/image_perturbation.h"

#include <algorithm>
#include <stdexcept>

namespace servobench {

std::mt19937_64 EpisodeStream(uint64_t seed, const char (&tag)[5]) {
  uint32_t salt = 0;
  for (int i = 0; i < 4; ++i) salt = salt << 8 | static_cast<unsigned char>(tag[i]);
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), salt};
  return std::mt19937_64(seq);
}

const char* ImageStageName(ImageStage stage) {
  switch (stage) {
    case ImageStage::kScene: return "scene";
    case ImageStage::kMotion: return "motion";
    case ImageStage::kOptics: return "optics";
    case ImageStage::kExposure: return "exposure";
    case ImageStage::kSensor: return "sensor";
    case ImageStage::kOcclusion: return "occlusion";
    case ImageStage::kEncoding: return "encoding";
  }
  return "";
}

bool ImagePerturbationRegistry::Register(ImagePerturbationEntry entry) {
  for (auto it = entry.defaults.begin(); it != entry.defaults.end(); ++it) {
    if (const ImagePerturbationEntry* other = Owner(it.key())) {
      throw std::logic_error("image perturbation '" + entry.name + "': field " + it.key() + " is '" + other->name +
                             "''s already (perturbation.image's keys are flat)");
    }
  }
  return Registry::Register(std::move(entry));
}

const ImagePerturbationEntry* ImagePerturbationRegistry::Owner(const std::string& field) const {
  for (const ImagePerturbationEntry& e : entries()) {
    if (e.defaults.contains(field)) return &e;
  }
  return nullptr;
}

std::vector<const ImagePerturbationEntry*> ImagePerturbationRegistry::Chain() const {
  std::vector<const ImagePerturbationEntry*> chain;
  for (const ImagePerturbationEntry& e : entries()) chain.push_back(&e);
  // entries are in name order: a stable sort keeps it within a stage
  std::stable_sort(chain.begin(), chain.end(), [](const auto* a, const auto* b) { return a->stage < b->stage; });
  return chain;
}

ImagePerturbationRegistry& ImagePerturbations() {
  static ImagePerturbationRegistry registry;
  return registry;
}

Json ImagePerturbationConfig::ParamsOf(const ImagePerturbationEntry& entry) const {
  Json params = entry.defaults;
  for (auto it = params.begin(); it != params.end(); ++it) {
    if (given_.contains(it.key())) it.value() = given_[it.key()];
  }
  return params;
}

Json ImagePerturbationConfig::ToJson() const {
  Json all = Json::object();
  for (const ImagePerturbationEntry& e : ImagePerturbations().entries()) all.update(ParamsOf(e));
  return all;
}

void ImagePerturbationConfig::Read(const Json& j, const std::string& path) {
  if (!j.is_object()) throw ConfigError(path + ": expected an object, got " + std::string(j.type_name()));
  const ImagePerturbationRegistry& registry = ImagePerturbations();
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (registry.Owner(it.key())) continue;
    std::string known;
    for (const ImagePerturbationEntry& e : registry.entries()) {
      for (auto f = e.defaults.begin(); f != e.defaults.end(); ++f) known += (known.empty() ? "" : ", ") + f.key();
    }
    throw ConfigError(path + "." + it.key() + ": unknown key (known here: " + known + ")");
  }
  Json given = given_;
  for (const ImagePerturbationEntry& e : registry.entries()) {
    Json own = ParamsOf(e);
    bool any = false;
    for (auto f = e.defaults.begin(); f != e.defaults.end(); ++f) {
      if (j.contains(f.key())) {
        own[f.key()] = j[f.key()];
        any = true;
      }
    }
    if (!any) continue;
    const Json resolved = e.resolve(own, path);
    for (auto f = e.defaults.begin(); f != e.defaults.end(); ++f) {
      if (j.contains(f.key()) || given.contains(f.key())) given[f.key()] = resolved[f.key()];
    }
  }
  given_ = std::move(given);
}

std::vector<ParameterDoc> ImagePerturbationConfig::Document(const std::string& prefix) {
  std::vector<ParameterDoc> docs;
  for (const ImagePerturbationEntry& e : ImagePerturbations().entries()) {
    for (ParameterDoc d : e.parameters) {
      d.path = prefix + d.path;
      docs.push_back(std::move(d));
    }
  }
  return docs;
}

bool ImagePerturbationConfig::Any() const {
  for (const ImagePerturbationEntry& e : ImagePerturbations().entries()) {
    if (e.active(ParamsOf(e))) return true;
  }
  return false;
}

bool ImagePerturbationConfig::DrawsFromSeed() const {
  for (const ImagePerturbationEntry& e : ImagePerturbations().entries()) {
    const Json params = ParamsOf(e);
    if (e.active(params) && e.draws_from_seed(params)) return true;
  }
  return false;
}

std::vector<std::unique_ptr<ImageEffect>> ImagePerturbationConfig::Make(uint64_t seed) const {
  std::vector<std::unique_ptr<ImageEffect>> effects;
  for (const ImagePerturbationEntry* e : ImagePerturbations().Chain()) {
    const Json params = ParamsOf(*e);
    if (e->active(params)) effects.push_back(e->make(params, seed));
  }
  return effects;
}

}  // namespace servobench
