#include "datnav/dat/model.h"

#include <unistd.h>

#include <cassert>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "batched_matmul.h"
#include "blas.h"
#include "datnav/dat/torch_info.h"
#include "model_impl.h"
#include "torch_text.h"

namespace datnav::dat {
namespace {

constexpr std::int64_t kFormatVersion = 1;

std::string shape_text(const torch::Tensor& t) {
  std::ostringstream out;
  out << t.sizes();
  return out.str();
}

}  // namespace

DatModel::DatModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {
  (void)blas_info();  // sets OpenBLAS up before the first product (blas.cpp)
}
DatModel::DatModel(DatModel&&) noexcept = default;
DatModel& DatModel::operator=(DatModel&&) noexcept = default;
DatModel::~DatModel() = default;

namespace {
// A DATNAV_MATMUL that names no path is refused before any product runs.
Expected<bool> check_matmul_path() {
  const MatmulPathChoice choice = matmul_path_from_env();
  if (!choice.error.empty()) return make_error("DATNAV_MATMUL", choice.error);
  return true;
}
}  // namespace

Expected<DatModel> DatModel::create(const DatConfig& config, std::uint64_t seed) {
  if (auto path = check_matmul_path(); !path) return path.error();
  auto valid = validate_config(config);
  if (!valid) return valid.error();
  torch::manual_seed(seed);
  return DatModel(std::make_unique<Impl>(config));
}

const DatConfig& DatModel::config() const { return impl_->config; }

ModelDims DatModel::dims() const {
  ModelDims d;
  d.search = impl_->net->search->output_dim();
  d.navigation = impl_->net->navigation_dim();
  d.fusion = impl_->net->fusion_dim();
  d.lstm = impl_->config.lstm_hidden;
  for (const auto& p : impl_->net->parameters()) d.parameters += p.numel();
  return d;
}

std::vector<std::string> DatModel::parameter_names() const {
  std::vector<std::string> names;
  for (const auto& p : impl_->net->named_parameters()) names.push_back(p.key());
  return names;
}

void DatModel::set_training(bool training) { impl_->net->train(training); }

void DatModel::reset(int batch) { impl_->reset(batch); }

void DatModel::reset_agent(int index) {
  assert(index >= 0 && index < impl_->batch);
  torch::NoGradGuard no_grad;
  std::get<0>(impl_->state).select(1, index).zero_();
  std::get<1>(impl_->state).select(1, index).zero_();
}

std::vector<StepOutput> DatModel::step(const std::vector<StepInput>& inputs) {
  assert(static_cast<int>(inputs.size()) == impl_->batch);
  const auto blas_lock = lock_blas_if_unsafe();
  torch::NoGradGuard no_grad;
  const auto batch = impl_->make_batch(inputs);
  const auto out = impl_->net->forward(batch, impl_->state);
  impl_->state = out.state;
  const auto logits = out.logits.contiguous();
  const auto values = out.value.contiguous();
  const float* l = logits.data_ptr<float>();
  const float* v = values.data_ptr<float>();
  torch::Tensor navigation;
  if (out.navigation.defined()) navigation = out.navigation.contiguous();
  const std::int64_t nav = navigation.defined() ? navigation.size(1) : 0;
  std::vector<StepOutput> result(inputs.size());
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    for (int a = 0; a < kNumActions; ++a) result[i].logits[a] = l[i * kNumActions + a];
    result[i].value = v[i];
    if (nav > 0) {
      const float* n = navigation.data_ptr<float>() + static_cast<std::int64_t>(i) * nav;
      result[i].navigation.assign(n, n + nav);
    }
  }
  return result;
}

std::vector<std::string> DatModel::parameters_without_gradient(
    const std::vector<std::vector<StepInput>>& steps) {
  assert(!steps.empty());
  auto& net = impl_->net;
  net->zero_grad();
  auto state = net->zero_state(static_cast<int>(steps.front().size()));
  torch::Tensor loss = torch::zeros({});
  for (const auto& inputs : steps) {
    const auto out = net->forward(impl_->make_batch(inputs), state);
    state = out.state;
    loss = loss + out.logits.sum() + out.value.sum();
  }
  loss.backward();
  std::vector<std::string> missing;
  for (const auto& p : net->named_parameters()) {
    const auto& grad = p.value().grad();
    if (!grad.defined() || grad.abs().sum().item<double>() == 0.0) missing.push_back(p.key());
  }
  net->zero_grad();
  return missing;
}

void write_model(const DatModel::Impl& impl, torch::serialize::OutputArchive& archive) {
  archive.write("datnav_dat_format", torch::tensor(kFormatVersion));
  archive.write("datnav_dat_config", text_tensor(config_to_text(impl.config)));
  // Flat "a.b.c" keys (Module::save nests archives), so that load() can name
  // a missing or mis-shaped parameter.
  torch::serialize::OutputArchive weights;
  for (const auto& p : impl.net->named_parameters()) weights.write(p.key(), p.value());
  for (const auto& b : impl.net->named_buffers()) weights.write(b.key(), b.value(), true);
  archive.write("weights", weights);
}

Expected<bool> save_archive(torch::serialize::OutputArchive& archive, const std::string& path,
                            const std::string& what) {
  // Serialised in memory first: LibTorch's file writer finishes the zip in a
  // destructor, where a full disk would throw out of a noexcept function and
  // abort the process. The bytes are then written, flushed, synced and renamed
  // here, where every failure is checked.
  std::ostringstream bytes;
  try {
    archive.save_to(bytes);
  } catch (const std::exception& e) {
    return make_error(path, "cannot serialise the " + what + ": " + e.what());
  }
  const std::string data = std::move(bytes).str();
  const std::string tmp = path + ".tmp";
  auto failed = [&](const std::string& problem) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    return make_error(path, "cannot write the " + what + ": " + problem +
                                (errno == ENOSPC ? " (disk full)" : ""));
  };
  errno = 0;
  std::FILE* file = std::fopen(tmp.c_str(), "wb");
  if (!file) return failed(std::strerror(errno));
  const bool written = std::fwrite(data.data(), 1, data.size(), file) == data.size() &&
                       std::fflush(file) == 0 && ::fsync(fileno(file)) == 0;
  const int write_errno = errno;
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed) {
    errno = written ? errno : write_errno;
    return failed(std::strerror(errno));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return failed(ec.message());
  return true;
}

Expected<bool> DatModel::save(const std::string& path) const {
  torch::serialize::OutputArchive archive;
  write_model(*impl_, archive);
  return save_archive(archive, path);
}

Expected<bool> open_archive(const std::string& path, torch::serialize::InputArchive& archive) {
  try {
    archive.load_from(path);
  } catch (const std::exception&) {
    return make_error(path, "not a readable DAT checkpoint (missing, corrupt or truncated)");
  }
  return true;
}

Expected<DatModel> DatModel::load(const std::string& path) {
  if (auto matmul = check_matmul_path(); !matmul) return matmul.error();
  torch::serialize::InputArchive archive;
  auto opened = open_archive(path, archive);
  if (!opened) return opened.error();
  torch::Tensor version, config_text;
  if (!archive.try_read("datnav_dat_format", version) ||
      !archive.try_read("datnav_dat_config", config_text)) {
    return make_error(path, "not a DAT checkpoint (no datnav_dat_format / config record)");
  }
  if (version.item<std::int64_t>() != kFormatVersion) {
    return make_error(path, "DAT checkpoint format " +
                                std::to_string(version.item<std::int64_t>()) +
                                ", this datnav reads format " + std::to_string(kFormatVersion));
  }
  auto config = config_from_text(tensor_text(config_text));
  if (!config) return make_error(path, config.error().message);
  auto model = DatModel(std::make_unique<Impl>(*config));
  torch::serialize::InputArchive weights;
  if (!archive.try_read("weights", weights)) {
    return make_error(path, "DAT checkpoint has no weights record");
  }
  torch::NoGradGuard no_grad;
  auto check = [&](const std::string& name, torch::Tensor& target) -> std::string {
    torch::Tensor stored;
    if (!weights.try_read(name, stored)) return "parameter '" + name + "' is missing";
    if (stored.sizes() != target.sizes()) {
      return "parameter '" + name + "' has shape " + shape_text(stored) +
             " but the checkpoint's config needs " + shape_text(target);
    }
    target.copy_(stored);
    return "";
  };
  std::size_t expected = 0;
  for (auto& p : model.impl_->net->named_parameters()) {
    const auto problem = check(p.key(), p.value());
    if (!problem.empty()) return make_error(path, problem);
    ++expected;
  }
  for (auto& b : model.impl_->net->named_buffers()) {
    const auto problem = check(b.key(), b.value());
    if (!problem.empty()) return make_error(path, problem);
    ++expected;
  }
  if (weights.keys().size() != expected) {
    return make_error(path, "DAT checkpoint holds " + std::to_string(weights.keys().size()) +
                                " tensors but its config needs " + std::to_string(expected));
  }
  return model;
}

}  // namespace datnav::dat
