#include "particles.hpp"

namespace slosh {

void Particles::resize(std::size_t n) {
  x.resize(n);
  y.resize(n);
  u.resize(n);
  v.resize(n);
  rho.resize(n);
  m.resize(n);
  id.resize(n);
}

namespace {
template <class T>
void apply_order(std::vector<T>& a, const std::vector<std::uint32_t>& order, std::vector<T>& tmp) {
  tmp.resize(a.size());
  for (std::size_t k = 0; k < order.size(); ++k) tmp[k] = a[order[k]];
  a.swap(tmp);
}
}  // namespace

void Particles::permute(const std::vector<std::uint32_t>& order) {
  std::vector<double> tmp;
  apply_order(x, order, tmp);
  apply_order(y, order, tmp);
  apply_order(u, order, tmp);
  apply_order(v, order, tmp);
  apply_order(rho, order, tmp);
  apply_order(m, order, tmp);
  if (!dux.empty()) {
    apply_order(dux, order, tmp);
    apply_order(duy, order, tmp);
  }
  std::vector<std::int64_t> tmp_id;
  apply_order(id, order, tmp_id);
}

}  // namespace slosh
