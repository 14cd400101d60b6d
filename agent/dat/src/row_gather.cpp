#include "row_gather.h"

#include <cstring>

namespace datnav::dat {
namespace {

struct GatherRows : torch::autograd::Function<GatherRows> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& table_in,
                               const torch::Tensor& index_in) {
    const auto table = table_in.contiguous(), index = index_in.contiguous();
    const auto rows = table.size(0), width = table.size(1), picks = index.size(0);
    const std::int64_t* at = index.data_ptr<std::int64_t>();
    for (std::int64_t i = 0; i < picks; ++i) {
      TORCH_CHECK(at[i] >= 0 && at[i] < rows, "gather_rows: index ", at[i], " outside 0..",
                  rows - 1);
    }
    auto out = torch::empty({picks, width}, table.options());
    const float* from = table.data_ptr<float>();
    float* to = out.data_ptr<float>();
    const auto bytes = static_cast<std::size_t>(width) * sizeof(float);
    for (std::int64_t i = 0; i < picks; ++i)
      std::memcpy(to + i * width, from + at[i] * width, bytes);
    ctx->save_for_backward({index});
    ctx->saved_data["rows"] = rows;
    return out;
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto index = ctx->get_saved_variables()[0];
    const auto dout = grads[0].contiguous();
    const auto width = dout.size(1), picks = index.size(0);
    auto dtable = torch::zeros({ctx->saved_data["rows"].toInt(), width}, dout.options());
    const std::int64_t* at = index.data_ptr<std::int64_t>();
    const float* from = dout.data_ptr<float>();
    float* to = dtable.data_ptr<float>();
    // index_add's order: pick by pick, each row's values added elementwise.
    for (std::int64_t i = 0; i < picks; ++i) {
      float* row = to + at[i] * width;
      const float* add = from + i * width;
      for (std::int64_t j = 0; j < width; ++j) row[j] += add[j];
    }
    return {dtable, torch::Tensor()};
  }
};

}  // namespace

torch::Tensor gather_rows(const torch::Tensor& table, const torch::Tensor& index) {
  TORCH_CHECK(table.dim() == 2 && index.dim() == 1,
              "gather_rows: a [N, P] table and an [M] index, got ", table.sizes(), " and ",
              index.sizes());
  if (table.device() != torch::kCPU || table.scalar_type() != torch::kFloat ||
      index.device() != torch::kCPU || index.scalar_type() != torch::kInt64) {
    return table.index_select(0, index);
  }
  return GatherRows::apply(table, index);
}

}  // namespace datnav::dat
