#include "modules.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "batched_matmul.h"
#include "datnav/dat/tomg.h"
#include "row_gather.h"
#include "softmax.h"

namespace datnav::dat {
namespace {

namespace nn = torch::nn;
using torch::indexing::Slice;

torch::Tensor uniform_parameter(std::vector<std::int64_t> shape, double fan_in) {
  const double bound = 1.0 / std::sqrt(fan_in);
  return torch::empty(shape).uniform_(-bound, bound);
}

// Mean over the valid nodes; 0 for an agent with none.
torch::Tensor masked_mean(const torch::Tensor& y, const torch::Tensor& mask) {
  const auto count = mask.sum(1, /*keepdim=*/true).clamp_min(1.0);
  return (y * mask.unsqueeze(-1)).sum(1) / count;
}

}  // namespace

torch::Tensor conv_gather_index(const std::vector<int>& valid, int length, int dilation,
                                bool circle) {
  const auto batch = static_cast<std::int64_t>(valid.size());
  auto index = torch::empty({batch, length, 3}, torch::kInt64);
  auto acc = index.accessor<std::int64_t, 3>();
  for (std::int64_t b = 0; b < batch; ++b) {
    for (int l = 0; l < length; ++l) {
      for (int tap = -1; tap <= 1; ++tap) {
        const int source = conv_source_node(l, tap, dilation, valid[b], circle);
        acc[b][l][tap + 1] = b * (length + 1) + (source < 0 ? length : source);
      }
    }
  }
  return index;
}

torch::Tensor valid_mask(const std::vector<int>& valid, int length) {
  auto mask = torch::zeros({static_cast<std::int64_t>(valid.size()), length});
  float* m = mask.data_ptr<float>();
  for (std::size_t b = 0; b < valid.size(); ++b) {
    std::fill(m + b * static_cast<std::size_t>(length),
              m + b * static_cast<std::size_t>(length) + std::min(valid[b], length), 1.0f);
  }
  return mask;
}

// ---------------------------------------------------------------- TAMSA

TamsaImpl::TamsaImpl(const DatConfig& config)
    : circle(config.circle_padding),
      target_aware(config.target_aware),
      implicit_nodes(config.implicit_nodes),
      channels(config.nav_hidden) {
  dilations = config.multi_scale ? std::vector<int>{0, 1, 2} : std::vector<int>{1};
  for (int d : dilations) {
    if (d == 0) {
      point = register_module("point", FastLinear(channels, implicit_nodes));
    } else {
      const std::string name = "conv_d" + std::to_string(d);
      conv_weights.push_back(register_parameter(
          name + "_weight", uniform_parameter({implicit_nodes, channels, 3}, channels * 3.0)));
      conv_biases.push_back(
          register_parameter(name + "_bias", uniform_parameter({implicit_nodes}, channels * 3.0)));
    }
  }
  scale_weights =
      register_parameter("scale_weights", torch::full({static_cast<std::int64_t>(dilations.size())},
                                                      1.0 / static_cast<double>(dilations.size())));
  if (target_aware) {
    gate1 = register_module("gate1", FastLinear(config.num_categories(), channels));
    gate2 = register_module("gate2", FastLinear(channels, channels));
  }
  out = register_module("out", FastLinear(implicit_nodes * channels, channels));
}

torch::Tensor TamsaImpl::kernel(const torch::Tensor& y, const std::vector<int>& valid) {
  const auto batch = y.size(0), length = y.size(1), c = y.size(2);
  const auto padded = torch::cat({y, torch::zeros({batch, 1, c}, y.options())}, 1).reshape({-1, c});
  auto h = torch::zeros({batch, length, implicit_nodes}, y.options());
  std::size_t conv = 0;
  for (std::size_t k = 0; k < dilations.size(); ++k) {
    torch::Tensor branch;
    if (dilations[k] == 0) {
      branch = point(y);
    } else {
      const auto index =
          conv_gather_index(valid, static_cast<int>(length), dilations[k], circle).to(y.device());
      // gather_rows, not index_select: its backward adds one row at a time (row_gather.h).
      const auto taps = gather_rows(padded, index.view({-1})).view({batch, length, 3, c});
      // sum over taps j and channels c of taps[b,l,j,c] w[p,c,j]: one matrix
      // product [B*L, 3C] x [3C, P] (einsum took several small batched ones).
      const auto w = conv_weights[conv].permute({2, 1, 0}).reshape({3 * c, implicit_nodes});
      branch = taps.reshape({batch * length, 3 * c}).matmul(w).view({batch, length, -1}) +
               conv_biases[conv];
      ++conv;
    }
    h = h + scale_weights[static_cast<std::int64_t>(k)] * branch;
  }
  return h * valid_mask(valid, static_cast<int>(length)).to(y.device()).unsqueeze(-1);
}

torch::Tensor TamsaImpl::forward(const torch::Tensor& y, const std::vector<int>& valid,
                                 const torch::Tensor& target_one_hot) {
  const auto h = kernel(y, valid);
  auto aggregated = batched_matmul(h, y, /*transpose_a=*/true);  // Y~ = H^T Y: [B, P, C]
  if (target_aware) {
    const auto gate = torch::relu(gate2(torch::relu(gate1(target_one_hot))));
    aggregated = aggregated * gate.unsqueeze(1);  // Y^
  }
  return torch::relu(out(aggregated.flatten(1))) + aggregated.mean(1);
}

// ---------------------------------------------------------------- navigation thinking

NavigationImpl::NavigationImpl(const DatConfig& c) : config(c) {
  const int hidden = c.nav_hidden;
  dropout = register_module("dropout", nn::Dropout(c.nav_dropout));
  if (c.structure == Structure::PartiallySeparated) {
    separated = register_module(
        "separated", FastLinear(c.image_channels + c.num_categories() * c.object_dim(), hidden));
    return;
  }
  fc1 = register_module("fc1", FastLinear(c.memory_node_inputs(), 16));
  norm = register_module("norm", nn::LayerNorm(nn::LayerNormOptions({16})));
  fc2 = register_module("fc2", FastLinear(16, hidden));
  switch (c.aggregator) {
    case Aggregator::AveragePool:
      break;
    case Aggregator::Transformer:
      transformer = register_module(
          "transformer", nn::TransformerEncoderLayer(nn::TransformerEncoderLayerOptions(hidden, 4)
                                                         .dim_feedforward(2 * hidden)
                                                         .dropout(0.0)));
      break;
    case Aggregator::Tcn:
      tcn1 = register_module(
          "tcn1", nn::Conv1d(nn::Conv1dOptions(hidden, hidden, 3).padding(1).dilation(1)));
      tcn2 = register_module(
          "tcn2", nn::Conv1d(nn::Conv1dOptions(hidden, hidden, 3).padding(2).dilation(2)));
      break;
    case Aggregator::Dynamic:
      tamsa = register_module("tamsa", Tamsa(c));
      break;
  }
}

torch::Tensor NavigationImpl::encode(const torch::Tensor& tomg, const std::vector<int>& valid) {
  const auto y = torch::relu(fc2(norm(fc1(tomg))));
  return y * valid_mask(valid, static_cast<int>(tomg.size(1))).to(y.device()).unsqueeze(-1);
}

torch::Tensor NavigationImpl::forward(const StepBatch& batch, const torch::Tensor& target_one_hot) {
  if (config.structure == Structure::PartiallySeparated) {
    const auto input = torch::cat({batch.image.mean({2, 3}), batch.objects.flatten(1)}, 1);
    return dropout(torch::relu(separated(input)));
  }
  const int length = static_cast<int>(batch.tomg.size(1));
  const auto mask = valid_mask(batch.tomg_valid, length).to(batch.tomg.device());
  const auto y = encode(batch.tomg, batch.tomg_valid);
  torch::Tensor nt;
  switch (config.aggregator) {
    case Aggregator::AveragePool:
      nt = masked_mean(y, mask);
      break;
    case Aggregator::Transformer: {
      // Padding keys are masked; an agent with no node attends to all (zero)
      // rows instead, so that no softmax row is empty (its NT is zeroed below).
      auto padding = mask.eq(0);
      padding.index_put_({mask.sum(1).eq(0)}, false);
      const auto out =
          transformer->forward(y.transpose(0, 1), torch::Tensor(), padding).transpose(0, 1);
      nt = masked_mean(out, mask);
      break;
    }
    case Aggregator::Tcn: {
      const auto m = mask.unsqueeze(1);
      auto x = torch::relu(tcn1(y.transpose(1, 2))) * m;
      x = torch::relu(tcn2(x)) * m;
      nt = masked_mean(x.transpose(1, 2), mask);
      break;
    }
    case Aggregator::Dynamic:
      nt = tamsa(y, batch.tomg_valid, target_one_hot);
      break;
  }
  const auto seen = (mask.sum(1, /*keepdim=*/true) > 0).to(nt.dtype());
  return dropout(nt) * seen;  // exactly zero while the TOMG is empty
}

// ---------------------------------------------------------------- search thinking

SearchImpl::SearchImpl(const DatConfig& c) : config(c) {
  object1 = register_module("object1", FastLinear(c.object_dim(), c.object_hidden));
  object2 = register_module("object2", FastLinear(c.object_hidden, c.object_embed));
  action = register_module("action", FastLinear(kNumActions, c.action_embed));
  if (!c.associate) {
    baseline_image = register_module(
        "baseline_image",
        nn::Conv2d(nn::Conv2dOptions(c.image_channels, c.baseline_image_channels, 1)));
    return;
  }
  const int categories = c.num_categories();
  intrinsic =
      register_parameter("intrinsic", torch::full({categories, categories}, 1.0 / categories));
  mixing = register_parameter("mixing", torch::full({2}, 0.5));
  target1 = register_module("target1", FastLinear(categories, 32));
  target2 = register_module("target2", FastLinear(32, c.target_embed));
  query =
      register_module("query", FastLinear(c.image_channels + c.target_embed, c.association_hidden));
  key = register_module("key", FastLinear(c.object_dim(), c.association_hidden));
  // No bias: a constant added to every row's score does not change the softmax.
  head_mix = register_module("head_mix",
                             FastLinear(nn::LinearOptions(c.association_heads, 1).bias(false)));
  attention_dropout = register_module("attention_dropout", nn::Dropout(c.attention_dropout));
  semantic = register_parameter("semantic", torch::randn({categories, c.semantic_embed}) /
                                                std::sqrt(static_cast<double>(c.semantic_embed)));
  image_q = register_module("image_q", FastLinear(c.semantic_embed, c.image_attention_hidden));
  // No key bias: it adds the same q.b to every cell's score, which the softmax ignores.
  image_k = register_module(
      "image_k",
      FastLinear(nn::LinearOptions(c.image_channels, c.image_attention_hidden).bias(false)));
  if (c.image_branch == ImageBranch::Spatial) {
    spatial_image = register_module(
        "spatial_image",
        nn::Conv2d(nn::Conv2dOptions(c.image_channels, c.baseline_image_channels, 1)));
    return;
  }
  image_v = register_module("image_v", FastLinear(c.image_channels, c.image_attention_hidden));
  image_o = register_module("image_o", FastLinear(c.image_attention_hidden, c.image_attention_out));
}

int SearchImpl::output_dim() const {
  const int objects = config.num_categories() * config.object_embed;
  if (!config.associate) {
    return config.baseline_image_channels * config.image_grid * config.image_grid + objects +
           config.action_embed;
  }
  const int image = config.image_branch == ImageBranch::Spatial
                        ? config.baseline_image_channels * config.image_grid * config.image_grid
                        : config.num_categories() * config.image_attention_out;
  return objects + image + config.action_embed;
}

torch::Tensor SearchImpl::association(const StepBatch& batch, const torch::Tensor& target_one_hot) {
  const auto b = batch.objects.size(0);
  // Intrinsic attention: column `target` of the column-softmaxed 22 x 22 matrix.
  const auto intrinsic_g = target_one_hot.matmul(torch::softmax(intrinsic, 0).t());
  // Adaptive attention: query from the image and the target, keys from the
  // object rows, rows below the confidence threshold zeroed.
  const auto target = torch::relu(target2(torch::relu(target1(target_one_hot))));
  const auto q = torch::relu(query(torch::cat({batch.image.mean({2, 3}), target}, 1)));
  const auto confidence = batch.objects.select(2, config.object_appearance + 4);
  const auto keep = confidence.ge(config.association_confidence).to(batch.objects.dtype());
  const auto k = torch::relu(key(batch.objects * keep.unsqueeze(-1)));
  const int heads = config.association_heads, head_dim = config.association_hidden / heads;
  // Per head, the query against each object row: [B, 22, heads] (a broadcast
  // product and a sum; an einsum here cost more than the rest of the step).
  auto scores =
      (k.view({b, config.num_categories(), heads, head_dim}) * q.view({b, 1, heads, head_dim}))
          .sum(-1) /
      std::sqrt(static_cast<double>(head_dim));
  scores = attention_dropout(scores);
  const auto adaptive_g = torch::softmax(head_mix(scores).squeeze(-1), 1);
  const auto w = torch::softmax(mixing, 0);
  return w[0] * intrinsic_g + w[1] * adaptive_g;
}

torch::Tensor SearchImpl::forward(const StepBatch& batch, const torch::Tensor& target_one_hot) {
  const auto b = batch.objects.size(0);
  const auto objects = torch::relu(object2(torch::relu(object1(batch.objects))));
  const auto previous = torch::relu(action(batch.previous_action));
  if (!config.associate) {
    const auto image = torch::relu(baseline_image(batch.image)).flatten(1);
    return torch::cat({image, objects.flatten(1), previous}, 1);
  }
  const auto g = association(batch, target_one_hot);  // [B, 22]
  // S^ = S G (eq. 1), G scaled by 22 so that a uniform association leaves S as it is.
  const auto objects_hat = objects * (g * config.num_categories()).unsqueeze(-1);
  // Image attention (eq. 2-4): query D = G-weighted semantics, key/value = image cells.
  const int heads = config.image_attention_heads, hidden = config.image_attention_hidden;
  const auto d = g.unsqueeze(-1) * semantic.unsqueeze(0);  // [B, 22, E]
  // [B, grid^2, C], contiguous: a Linear of a transposed 3-D input is a bmm over B.
  const auto cells = batch.image.flatten(2).transpose(1, 2).contiguous();
  // Per agent and head, one small product each, read and written in the
  // Linears' [B, T, NH * hd] layout (batched_matmul.h: LibTorch's bmm spent
  // most of a PPO update on these products, and splitting the heads into
  // items of their own cost a copy of every tensor forward and backward).
  // [B * NH, 22, grid^2]; softmax.h: torch::softmax over the cells, the same
  // values, faster.
  const auto attention = softmax_last_dim(
      head_scores(image_q(d), image_k(cells), heads, 1.0 / std::sqrt(static_cast<double>(hidden))));
  if (config.image_branch == ImageBranch::Spatial) {
    // Each cell's share of the attention of every row and head ([B, grid^2]),
    // scaled so that a uniform attention gives 1 everywhere.
    const auto cells_n = static_cast<double>(cells.size(1));
    const auto weight = attention.view({b, heads, -1, attention.size(2)}).mean(1).sum(1) *
                        (cells_n / config.num_categories());
    const auto map = torch::relu(spatial_image(batch.image));  // [B, C', grid, grid]
    const auto image_hat = map * weight.view({b, 1, map.size(2), map.size(3)});
    return torch::cat({objects_hat.flatten(1), image_hat.flatten(1), previous}, 1);
  }
  const auto image_hat = image_o(head_values(attention, image_v(cells), heads));  // [B, 22, out]
  return torch::cat({objects_hat.flatten(1), image_hat.flatten(1), previous}, 1);
}

// ---------------------------------------------------------------- the whole network

DatNetImpl::DatNetImpl(const DatConfig& c) : config(c) {
  search = register_module("search", Search(c));
  if (c.tomg) navigation = register_module("navigation", Navigation(c));
  const int concat = search->output_dim() + navigation_dim();
  if (c.adaptive_fusion) {
    if (c.fusion_layer_norm) {
      fusion_norm = register_module("fusion_norm", nn::LayerNorm(nn::LayerNormOptions({concat})));
    }
    fusion = register_module("fusion", FastLinear(concat, c.fusion_out));
  }
  lstm = register_module(
      "lstm", nn::LSTM(nn::LSTMOptions(fusion_dim(), c.lstm_hidden).num_layers(c.lstm_layers)));
  actor = register_module("actor", FastLinear(c.lstm_hidden, kNumActions));
  critic1 = register_module("critic1", FastLinear(c.lstm_hidden, c.critic_hidden));
  critic2 = register_module("critic2", FastLinear(c.critic_hidden, 1));
  // The authors' actor initialisation: small column-normalised weights, zero bias,
  // so that the first policy is close to uniform.
  torch::NoGradGuard no_grad;
  auto w = torch::randn_like(actor->weight);
  actor->weight.copy_(w * 0.01 / w.pow(2).sum(1, true).sqrt());
  actor->bias.zero_();
  for (auto& p : lstm->named_parameters()) {
    if (p.key().find("bias") != std::string::npos) p.value().zero_();
  }
}

int DatNetImpl::navigation_dim() const { return config.tomg ? config.nav_hidden : 0; }

int DatNetImpl::fusion_dim() const {
  return config.adaptive_fusion ? config.fusion_out : search->output_dim() + navigation_dim();
}

std::tuple<torch::Tensor, torch::Tensor> DatNetImpl::zero_state(int batch) const {
  return {torch::zeros({config.lstm_layers, batch, config.lstm_hidden}),
          torch::zeros({config.lstm_layers, batch, config.lstm_hidden})};
}

torch::Tensor DatNetImpl::lstm_input(const StepBatch& batch, torch::Tensor* navigation_out) {
  const auto target_one_hot =
      torch::one_hot(batch.target, config.num_categories()).to(batch.objects.dtype());
  auto st = search(batch, target_one_hot);
  torch::Tensor x = st;
  if (navigation) {
    auto nt = navigation(batch, target_one_hot);
    if (config.structure == Structure::CompletelySeparated) {
      // Once the target has been seen, the action comes from navigation thinking alone.
      const auto searching =
          torch::tensor(std::vector<float>(batch.tomg_valid.begin(), batch.tomg_valid.end()))
              .eq(0)
              .to(st.dtype())
              .unsqueeze(1);
      st = st * searching;
    }
    x = torch::cat({nt, st}, 1);
    if (navigation_out) *navigation_out = nt;
  }
  if (config.adaptive_fusion) {
    if (config.fusion_layer_norm) x = fusion_norm(x);
    // DT (eq. 10), then a ReLU (a departure, docs/dat.md: without it the
    // LSTM input drifts to a std of about 6 within a few hundred imitation
    // updates and the policy stops depending on its inputs).
    x = torch::relu(fusion(x));
  }
  return x;
}

NetOutput DatNetImpl::forward(const StepBatch& batch,
                              const std::tuple<torch::Tensor, torch::Tensor>& state) {
  NetOutput out;
  const auto x = lstm_input(batch, &out.navigation);
  auto [sequence, next] = lstm(x.unsqueeze(0), state);
  const auto hidden = sequence.squeeze(0);
  out.logits = actor(hidden);
  out.value = critic2(critic1(hidden)).squeeze(-1);
  out.state = next;
  return out;
}

NetOutput DatNetImpl::forward_sequence(const StepBatch& batch, std::int64_t steps,
                                       const std::tuple<torch::Tensor, torch::Tensor>& state,
                                       const torch::Tensor& keep) {
  const auto rows = batch.objects.size(0);
  assert(steps > 0 && rows % steps == 0);
  const auto agents = rows / steps;
  const auto x = lstm_input(batch, nullptr).view({steps, agents, -1});
  auto h = std::get<0>(state), c = std::get<1>(state);
  std::vector<torch::Tensor> hidden;
  hidden.reserve(static_cast<std::size_t>(steps));
  for (std::int64_t t = 0; t < steps; ++t) {
    auto [sequence, next] = lstm(x[t].unsqueeze(0), std::make_tuple(h, c));
    hidden.push_back(sequence.squeeze(0));
    const auto k = keep[t].view({1, agents, 1});
    h = std::get<0>(next) * k;
    c = std::get<1>(next) * k;
  }
  const auto all = torch::cat(hidden, 0);  // [T * B, H], step-major
  NetOutput out;
  out.logits = actor(all);
  out.value = critic2(critic1(all)).squeeze(-1);
  out.state = {h, c};
  return out;
}

}  // namespace datnav::dat
