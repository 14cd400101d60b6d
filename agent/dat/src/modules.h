// LibTorch modules of the DAT family (internal to datnav_dat; never included by
// a public header). Shapes: B agents, 22 object rows, L memory nodes, P implicit
// nodes, C = nav_hidden channels.
#pragma once

#include <torch/torch.h>

#include <tuple>
#include <vector>

#include "batched_matmul.h"
#include "datnav/dat/config.h"

namespace datnav::dat {

// A batch of step inputs as tensors.
struct StepBatch {
  torch::Tensor image;            // [B, image_channels, grid, grid]
  torch::Tensor objects;          // [B, 22, object_dim]
  torch::Tensor target;           // [B] int64
  torch::Tensor previous_action;  // [B, 6] one-hot, zeros at the first step
  torch::Tensor tomg;             // [B, L, 11]
  std::vector<int> tomg_valid;    // B counts
};

// Gather table of a 3-tap temporal convolution with dilation `dilation` over
// L nodes of which valid[b] are real: [B, L, 3] int64 indices into the B * (L + 1)
// rows of the node features with one zero row appended per agent (index b * (L + 1) + L).
torch::Tensor conv_gather_index(const std::vector<int>& valid, int length, int dilation,
                                bool circle);
// [B, L] float mask of the valid nodes.
torch::Tensor valid_mask(const std::vector<int>& valid, int length);

// The target-aware multi-scale aggregator (paper eq. 8-9): Y [B, L, C] -> NT [B, C].
struct TamsaImpl : torch::nn::Module {
  explicit TamsaImpl(const DatConfig& config);
  // H [B, L, P] (zero on invalid nodes).
  torch::Tensor kernel(const torch::Tensor& y, const std::vector<int>& valid);
  torch::Tensor forward(const torch::Tensor& y, const std::vector<int>& valid,
                        const torch::Tensor& target_one_hot);

  std::vector<int> dilations;
  bool circle = true, target_aware = true;
  int implicit_nodes = 3, channels = 32;
  FastLinear point{nullptr};                  // dilation 0 (an FC layer)
  std::vector<torch::Tensor> conv_weights;    // [P, C, 3] per dilation >= 1
  std::vector<torch::Tensor> conv_biases;     // [P]
  torch::Tensor scale_weights;                // w_d, one per dilation
  FastLinear gate1{nullptr}, gate2{nullptr};  // one-hot target -> C -> C
  FastLinear out{nullptr};                    // flatten(P x C) -> C
};
TORCH_MODULE(Tamsa);

// Navigation thinking: Y = ReLU(LN(M W1) W2), the aggregator, dropout; NT is
// exactly zero for agents whose TOMG is empty.
struct NavigationImpl : torch::nn::Module {
  explicit NavigationImpl(const DatConfig& config);
  torch::Tensor encode(const torch::Tensor& tomg, const std::vector<int>& valid);  // Y, masked
  torch::Tensor forward(const StepBatch& batch, const torch::Tensor& target_one_hot);

  DatConfig config;
  FastLinear fc1{nullptr}, fc2{nullptr};
  torch::nn::LayerNorm norm{nullptr};
  Tamsa tamsa{nullptr};
  torch::nn::TransformerEncoderLayer transformer{nullptr};
  torch::nn::Conv1d tcn1{nullptr}, tcn2{nullptr};
  FastLinear separated{nullptr};  // partially separated: search inputs -> NT
  torch::nn::Dropout dropout{nullptr};
};
TORCH_MODULE(Navigation);

// Search thinking: DOA association G, S^ = S G, image attention, previous action -> ST.
struct SearchImpl : torch::nn::Module {
  explicit SearchImpl(const DatConfig& config);
  torch::Tensor association(const StepBatch& batch,
                            const torch::Tensor& target_one_hot);  // [B, 22]
  torch::Tensor forward(const StepBatch& batch, const torch::Tensor& target_one_hot);
  int output_dim() const;

  DatConfig config;
  FastLinear object1{nullptr}, object2{nullptr}, action{nullptr};
  torch::Tensor intrinsic;  // [22, 22] (object q, target t), softmax over q
  torch::Tensor mixing;     // [2]
  FastLinear target1{nullptr}, target2{nullptr};
  FastLinear query{nullptr}, key{nullptr}, head_mix{nullptr};
  torch::nn::Dropout attention_dropout{nullptr};
  torch::Tensor semantic;  // [22, semantic_embed]
  FastLinear image_q{nullptr}, image_k{nullptr}, image_v{nullptr}, image_o{nullptr};
  torch::nn::Conv2d baseline_image{nullptr};
  torch::nn::Conv2d spatial_image{nullptr};  // ImageBranch::Spatial's 1 x 1 convolution
};
TORCH_MODULE(Search);

struct NetOutput {
  torch::Tensor logits;      // [B, 6]
  torch::Tensor value;       // [B]
  torch::Tensor navigation;  // [B, C] or undefined
  std::tuple<torch::Tensor, torch::Tensor> state;
};

struct DatNetImpl : torch::nn::Module {
  explicit DatNetImpl(const DatConfig& config);
  NetOutput forward(const StepBatch& batch, const std::tuple<torch::Tensor, torch::Tensor>& state);
  // T steps of B agents at once: `batch` holds T * B rows, step-major (row
  // t * B + b); `keep` [T, B] is 0 where agent b's episode ended at step t (its
  // state is zeroed before step t + 1). Everything before the LSTM runs on all
  // rows in one call and the LSTM steps through time, so this equals T calls
  // of forward() (up to float rounding) with a fraction of their operator calls.
  // Returns logits [T * B, 6] and value [T * B]; state is the state after step T.
  NetOutput forward_sequence(const StepBatch& batch, std::int64_t steps,
                             const std::tuple<torch::Tensor, torch::Tensor>& state,
                             const torch::Tensor& keep);
  // The LSTM input of every row (search and navigation thinking, fusion).
  torch::Tensor lstm_input(const StepBatch& batch, torch::Tensor* navigation);
  int navigation_dim() const;
  int fusion_dim() const;
  std::tuple<torch::Tensor, torch::Tensor> zero_state(int batch) const;

  DatConfig config;
  Search search{nullptr};
  Navigation navigation{nullptr};
  torch::nn::LayerNorm fusion_norm{nullptr};
  FastLinear fusion{nullptr};
  torch::nn::LSTM lstm{nullptr};
  FastLinear actor{nullptr}, critic1{nullptr}, critic2{nullptr};
};
TORCH_MODULE(DatNet);

}  // namespace datnav::dat
