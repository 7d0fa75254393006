#include "rhs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <type_traits>

#include "summation.hpp"
#include "terms.hpp"

namespace slosh {

namespace {
// The pair loops take the neighbours of a particle kLanes at a time, one lane per neighbour
// (one AVX-512 vector of doubles, two AVX2 ones).
constexpr std::uint32_t kLanes = 8;

// Calls body(l, j) for the neighbours j = nb[k], k0 <= k < k1, kLanes at a time, lane
// l = (k - k0) % kLanes, as one vectorised loop per kLanes (omp simd: the body must be
// inlined and write its sums to lane l only). The lanes past k1 get j = self, the particle
// itself, whose r_ii = 0 adds exactly zero to every pair sum.
// After each block, block_done(k, m) is called with the block's first pair k and its number
// of pairs m (the lanes l < m), e.g. to store what the body left per lane.
template <class Body, class BlockDone>
inline __attribute__((always_inline)) void lane_loop(const std::uint32_t* nb, std::uint32_t k0,
                                                     std::uint32_t k1, std::uint32_t self,
                                                     Body&& body, BlockDone&& block_done) {
  for (std::size_t k = k0; k < k1; k += kLanes) {
    const std::uint32_t* __restrict nbk = nb + k;  // readable: NeighbourList::kReadPad
    const std::size_t left = k1 - k;
#pragma omp simd simdlen(8)
    for (std::size_t l = 0; l < kLanes; ++l) body(l, l < left ? nbk[l] : self);
    block_done(k, left < kLanes ? left : std::size_t{kLanes});
  }
}

template <class Body>
inline __attribute__((always_inline)) void lane_loop(const std::uint32_t* nb, std::uint32_t k0,
                                                     std::uint32_t k1, std::uint32_t self,
                                                     Body&& body) {
  lane_loop(nb, k0, k1, self, body, [](std::size_t, std::size_t) {});
}

// The geometry of a pair inside a lane loop, branch-free (Rhs::pair_geometry is its scalar
// twin): r_ij, |r_ij|^2, 1/|r_ij|^2, F_ij, grad_i W_ij = F r_ij and V_j. A coincident pair
// (|r_ij|^2 <= eps2; a padding lane, j = i, too) gets F = 0, so every term carrying grad W
// adds exactly zero; the kernel is evaluated unconditionally (no masked load).
inline __attribute__((always_inline)) terms::Pair lane_pair(double xi, double yi, double xj,
                                                            double yj, double Vj, double eps2,
                                                            const WendlandC2& ker) {
  terms::Pair q;
  q.rx = xi - xj;
  q.ry = yi - yj;
  q.r2 = q.rx * q.rx + q.ry * q.ry;
  const bool apart = q.r2 > eps2;
  q.inv_r2 = 1.0 / (apart ? q.r2 : 1.0);
  const double F = ker.F_masked(std::sqrt(q.r2));
  q.F = apart ? F : 0.0;
  q.fx = q.F * q.rx;
  q.fy = q.F * q.ry;
  q.Vj = Vj;
  return q;
}
}  // namespace

Physics Physics::from_case(const Case& c) {
  Physics ph;
  ph.domain = {c.tank.L, c.tank.D, c.tank.periodic};
  ph.dr = particle_spacing(c);
  ph.l = kernel_support(c);
  ph.h = 0.5 * ph.l;
  ph.rho0 = c.fluid.rho0;
  ph.mu = c.fluid.mu;
  ph.c0 = c.fluid.c0;
  ph.g = c.tank.periodic ? 0.0 : c.fluid.g;
  ph.no_slip = c.fluid.wall == WallCondition::NoSlip;
  ph.viscosity = c.numerics.viscosity;
  ph.turbulence = c.numerics.turbulence;
  ph.diffusion = c.numerics.density_diffusion;
  ph.shifting = c.numerics.shifting;
  ph.u_div_du = c.numerics.shifting_u_div_du;
  ph.tensile_control = c.numerics.tensile_control;
  ph.wall_hydrostatic = c.numerics.wall_hydrostatic && !c.tank.periodic;
  ph.lambda_renorm = c.numerics.lambda_renorm;
  ph.C_S = c.numerics.C_S;
  ph.C_delta = c.numerics.C_delta;
  ph.shift_R = c.numerics.shift_R;
  ph.shift_n = c.numerics.shift_n;
  ph.shift_U = c.numerics.shift_U > 0.0 ? c.numerics.shift_U
                                        : 2.0 * std::numbers::pi * c.motion.A * c.motion.f;
  ph.shift_cap = c.numerics.shift_cap;
  ph.shift_cap_knee = c.numerics.shift_cap_knee;
  ph.fs_blend_surface = c.numerics.fs_blend_surface;
  ph.fs_blend_layer = c.numerics.fs_blend_layer;
  // A doubly periodic box has no free surface: a small lambda there can only be lattice disorder,
  // where the surface rules (du = 0, or its tangential part only) would switch the shifting off
  // exactly where it is needed. Every particle is interior (the thresholds are not used).
  const double no_surface = -std::numeric_limits<double>::infinity();
  ph.lambda_surface = c.tank.periodic ? no_surface : c.numerics.fs_lambda_surface;
  ph.lambda_layer = c.tank.periodic ? no_surface : c.numerics.fs_lambda_layer;
  ph.skin = neighbour_skin(c);
  return ph;
}

void Derivatives::resize(std::size_t n) {
  x.resize(n);
  y.resize(n);
  u.resize(n);
  v.resize(n);
  rho.resize(n);
}

Rhs::Rhs(const Physics& phys) : phys_(phys), kernel_(phys.h), W0_(kernel_.W(phys.dr)) {
  // cells as large as the search radius 2h + skin, padded by the band of ghosts
  const double pad = kernel_.support() + phys.skin;
  grid_.setup(-pad, -pad, phys.domain.L + pad, phys.domain.D + pad, pad);
}

void Rhs::load_points(const double* x, const double* y, const double* u, const double* v,
                      const double* rho, const double* m, std::size_t nf) {
  // Verlet lists (neighbours.hpp): search again when a particle has moved half the skin
  // since the last search; the ghosts, of the particles within 2h + skin of a wall, are kept
  // with the candidates (their positions follow their sources below)
  const double support = kernel_.support(), skin = phys_.skin;
  bool search = skin <= 0.0 || !cand_valid_ || cand_x_.size() != nf;
  if (!search) {
    double d2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : d2)
    for (std::size_t i = 0; i < nf; ++i) {
      const double dx = x[i] - cand_x_[i], dy = y[i] - cand_y_[i];
      d2 = std::max(d2, dx * dx + dy * dy);
    }
    search = d2 > 0.25 * skin * skin;
  }
  if (search) build_ghosts(x, y, nf, phys_.domain, support + skin, phys_.no_slip, ghosts_);
  const std::size_t n = nf + ghosts_.size();
  for (auto* a : {&px_, &py_, &pu_, &pv_, &puv_, &pvv_, &prho_, &pp_, &pV_, &pgx_, &pgy_,
                  &pnD_, &plam_, &pdux_, &pduy_, &pgx1_, &pgy1_})
    a->resize(n);
  pdp1_.resize(ghosts_.size());
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < nf; ++i) {
    px_[i] = x[i];
    py_[i] = y[i];
    pu_[i] = puv_[i] = u[i];
    pv_[i] = pvv_[i] = v[i];
  }
  const auto& g = ghosts_;
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < g.size(); ++k) {
    const std::size_t i = nf + k, s = g.src[k];
    const double sx = g.sx[k], sy = g.sy[k];
    px_[i] = sx * x[s] + g.tx[k];
    py_[i] = sy * y[s] + g.ty[k];
    pu_[i] = sx * u[s];
    pv_[i] = sy * v[s];
    if (g.visc_sign[k] == 0) {
      puv_[i] = pu_[i];
      pvv_[i] = pv_[i];
    } else {
      puv_[i] = g.visc_sign[k] * u[s];
      pvv_[i] = g.visc_sign[k] * v[s];
    }
  }
  set_densities(rho, m, nf);
  if (search) {
    ++searches_;
    grid_.build(px_.data(), py_.data(), n);
    if (skin <= 0.0) {
      nbr_.build(grid_, px_.data(), py_.data(), nf, support);
      return;
    }
    cand_.build(grid_, px_.data(), py_.data(), nf, support + skin);
    cand_x_.assign(x, x + nf);
    cand_y_.assign(y, y + nf);
    cand_valid_ = true;
  }
  nbr_.filter(cand_, px_.data(), py_.data(), nf, support);
}

// Density, pressure and volume of every point (fluid, then ghosts from their sources), and
// the hydrostatic correction of the ghosts, which is proportional to the source density.
void Rhs::set_densities(const double* rho, const double* m, std::size_t nf) {
  const double c02 = phys_.c0 * phys_.c0, rho0 = phys_.rho0;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < nf; ++i) {
    prho_[i] = rho[i];
    pp_[i] = c02 * (rho[i] - rho0);  // equation of state (paper eq. 1)
    pV_[i] = m[i] / rho[i];
  }
  const auto& g = ghosts_;
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < g.size(); ++k) {
    const std::size_t i = nf + k, s = g.src[k];
    prho_[i] = prho_[s];
    pp_[i] = pp_[s];
    pV_[i] = pV_[s];
    // hydrostatic wall correction (Adami et al. 2012, eq. 27, one fluid source):
    // p_g = p_s + rho_s f . (x_g - x_s) with f = -phi j, phi = g + a_tank; per unit phi
    // dp_g = -rho_s (y_g - y_s): 2 rho_s d_s at the floor, -2 rho_s d_s at the roof, 0 across a
    // side wall, both in a corner. rho_g = rho_s + phi dp_g / c0^2 (equation of state); the
    // ghost keeps its source's volume, so that the mirror part still cancels pairwise.
    pdp1_[k] = phys_.wall_hydrostatic ? -rho[s] * (py_[i] - py_[s]) : 0.0;
  }
}

void Rhs::copy_to_ghosts(std::size_t nf, bool shifting_only) {
  const auto& g = ghosts_;
  const double inv_c02 = 1.0 / (phys_.c0 * phys_.c0);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < g.size(); ++k) {
    const std::size_t i = nf + k, s = g.src[k];
    const double sx = g.sx[k], sy = g.sy[k];
    if (shifting_only) {
      pdux_[i] = sx * pdux_[s];
      pduy_[i] = sy * pduy_[s];
    } else {
      pgx_[i] = sx * pgx_[s];  // mirrored <grad rho>
      pgy_[i] = sy * pgy_[s];
      // its hydrostatic part per unit phi: the gradient of the ghost field
      // rho(M x) + (rho_s / c0^2) f . (x - M x), i.e. S <grad rho>_s + (rho_s / c0^2)(I - S) f,
      // f = -phi j: in a liquid at rest the ghost gradient equals the source's (not its mirror)
      pgx1_[i] = sx * pgx1_[s];
      pgy1_[i] = sy * pgy1_[s];
      if (phys_.wall_hydrostatic) pgy1_[i] -= inv_c02 * prho_[s] * (1.0 - sy);
      pnD_[i] = pnD_[s];  // ||D|| is invariant under the mirror
      plam_[i] = plam_[s];
    }
  }
}

// Pass 1: renormalisation (MODEL.md section 3), lambda, <grad rho>^L, grad u, ||D||, and the
// raw shifting sum of Sun et al. (2019): sum [1 + R (W_ij / W(dr))^n] grad_i W_ij V_j.
void Rhs::pass_renormalisation(std::size_t nf) {
  L_.resize(3 * nf);
  nf_ = nf;
  if (classify_ || class_.size() != nf) {
    class_.resize(nf);
    classify_ = true;
  }
  gu_.resize(4 * nf);
  const double R = phys_.shift_R;
  const int nexp = phys_.shift_n;
  const bool shifting = phys_.shifting;
  const double inv_W0 = 1.0 / W0_;
  const double lam_min = phys_.lambda_renorm;
  const double inv_c02 = 1.0 / (phys_.c0 * phys_.c0);
  const bool n4 = nexp == 4;
  const double* __restrict px = px_.data();
  const double* __restrict py = py_.data();
  const double* __restrict pV = pV_.data();
  const double* __restrict prho = prho_.data();
  const double* __restrict pdp1 = pdp1_.data();
  const double* __restrict pu = pu_.data();
  const double* __restrict pv = pv_.data();
  const double* __restrict puv = puv_.data();
  const double* __restrict pvv = pvv_.data();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < nf; ++i) {
    const double xi = px_[i], yi = py_[i], rhoi = prho_[i], ui = pu_[i], vi = pv_[i];
    // the pairs k0 <= k < k1 of i; fluid neighbours first, then ghosts (the hydrostatic
    // correction), kLanes at a time: each sum runs in kLanes lanes (lane l takes the pairs
    // k0 + l + m kLanes), added in lane order at the end, so the order is fixed by the list
    // alone and the thread count does not change the bits. The lanes past k1 take i itself,
    // whose r_ii = 0 adds exactly zero to every sum.
    const std::uint32_t* nb = nbr_.of(i);
    const std::uint32_t self = static_cast<std::uint32_t>(i);
    // G1: the hydrostatic wall correction of the ghost densities, per unit phi
    enum { bxx, bxy, byy, grx, gry, g1x, g1y, guxx, guxy, guyx, guyy, sx, sy, nacc };
    alignas(64) double a[nacc][kLanes] = {};
    const auto pairs = [&](std::uint32_t k0, std::uint32_t k1, auto ghost, auto pow4)
                           __attribute__((always_inline)) {
      constexpr bool kGhost = decltype(ghost)::value;
      constexpr bool kPow4 = decltype(pow4)::value;
      const double* __restrict vx = kGhost ? puv : pu;
      const double* __restrict vy = kGhost ? pvv : pv;
      lane_loop(nb, k0, k1, self, [&](std::size_t l, std::uint32_t j)
                                      __attribute__((always_inline)) {
          const double rx = xi - px[j], ry = yi - py[j];
          const double r = std::sqrt(rx * rx + ry * ry);
          double W, F;
          kernel_.W_and_F(r, W, F);  // zero beyond the support
          const double FV = F * pV[j];
          const double fx = FV * rx, fy = FV * ry;  // grad_i W_ij V_j
          a[bxx][l] -= rx * fx;  // r_ji (x) grad W V, r_ji = -r_ij
          a[bxy][l] -= rx * fy;
          a[byy][l] -= ry * fy;
          const double drho = prho[j] - rhoi;
          a[grx][l] += drho * fx;
          a[gry][l] += drho * fy;
          if constexpr (kGhost) {
            const double drho1 = pdp1[j >= nf ? j - nf : 0] * inv_c02;  // per ghost
            a[g1x][l] += drho1 * fx;
            a[g1y][l] += drho1 * fy;
          }
          const double du = vx[j] - ui, dv = vy[j] - vi;
          a[guxx][l] += du * fx;
          a[guxy][l] += du * fy;
          a[guyx][l] += dv * fx;
          a[guyy][l] += dv * fy;
          // shifting weight 1 + R (W / W(dr))^n; n = 4 (the default) without the power loop
          const double w = W * inv_W0;
          double wn;
          if constexpr (kPow4) {
            const double w2 = w * w;
            wn = w2 * w2;
          } else {
            wn = std::pow(w, nexp);
          }
          const double fac = 1.0 + R * wn;
          a[sx][l] += fac * fx;
          a[sy][l] += fac * fy;
      });
    };
    const std::uint32_t nfl = nbr_.fluid_count(i), cnt = nbr_.count(i);
    if (n4) {
      pairs(0, nfl, std::false_type{}, std::true_type{});
      pairs(nfl, cnt, std::true_type{}, std::true_type{});
    } else {
      pairs(0, nfl, std::false_type{}, std::false_type{});
      pairs(nfl, cnt, std::true_type{}, std::false_type{});
    }
    double t[nacc] = {};  // the lanes of every sum, over both parts, added in lane order
    for (int q = 0; q < nacc; ++q)
      for (std::uint32_t l = 0; l < kLanes; ++l) t[q] += a[q][l];
    const double Bxx = t[bxx], Bxy = t[bxy], Byy = t[byy], Grx = t[grx], Gry = t[gry];
    const double G1x = t[g1x], G1y = t[g1y];
    const double Guxx = t[guxx], Guxy = t[guxy], Guyx = t[guyx], Guyy = t[guyy];
    const double Sx = shifting ? t[sx] : 0.0, Sy = shifting ? t[sy] : 0.0;
    // lambda = smallest eigenvalue of the symmetric B
    const double tr2 = 0.5 * (Bxx + Byy);
    const double dif = 0.5 * (Bxx - Byy);
    const double lam = tr2 - std::sqrt(dif * dif + Bxy * Bxy);
    double Lxx = 1, Lxy = 0, Lyy = 1;
    const double det = Bxx * Byy - Bxy * Bxy;
    if (classify_) {
      const std::uint8_t fs = lam < phys_.lambda_surface ? 2 : (lam < phys_.lambda_layer ? 1 : 0);
      class_[i] = static_cast<std::uint8_t>((lam >= lam_min && det > 0.0 ? 1 : 0) | (fs << 1));
    }
    if ((class_[i] & 1) && det > 0.0) {
      Lxx = Byy / det;
      Lxy = -Bxy / det;
      Lyy = Bxx / det;
    }
    L_[3 * i] = Lxx;
    L_[3 * i + 1] = Lxy;
    L_[3 * i + 2] = Lyy;
    plam_[i] = lam;
    pgx_[i] = Lxx * Grx + Lxy * Gry;  // <grad rho>^L = L G
    pgy_[i] = Lxy * Grx + Lyy * Gry;
    pgx1_[i] = Lxx * G1x + Lxy * G1y;
    pgy1_[i] = Lxy * G1x + Lyy * G1y;
    // grad u = G_u L  (row a: u component, column b: derivative)
    const double axx = Guxx * Lxx + Guxy * Lxy, axy = Guxx * Lxy + Guxy * Lyy;
    const double ayx = Guyx * Lxx + Guyy * Lxy, ayy = Guyx * Lxy + Guyy * Lyy;
    gu_[4 * i] = axx;
    gu_[4 * i + 1] = axy;
    gu_[4 * i + 2] = ayx;
    gu_[4 * i + 3] = ayy;
    // ||D|| = sqrt(2 D:D), D = (grad u + grad u^T) / 2
    const double dxy = 0.5 * (axy + ayx);
    pnD_[i] = std::sqrt(2.0 * (axx * axx + ayy * ayy + 2.0 * dxy * dxy));
    pdux_[i] = Sx;  // the raw shifting sum, turned into delta u by pass_shifting
    pduy_[i] = Sy;
  }
  copy_to_ghosts(nf, false);
}

// Pass 2: the consistent shifting velocity of Sun et al. (CMAME 348, 2019), eqs. of the
// delta+ scheme, with the free-surface treatment of Sun et al. (2017):
//   du*_i = -Ma (2h) c0 S_i = -2h U_max S_i,
//   lambda_i <  lambda_surface:                  du_i = 0,
//   lambda_surface <= lambda_i < lambda_layer:   du_i = (I - n_i (x) n_i) du*_i,
//                                                n_i = <grad lambda>_i / |<grad lambda>_i|,
//   otherwise                                    du_i = du*_i,
// then |du_i| <= shift_cap U_max (Antuono et al., Comput. Fluids 216, 2021); with
// shift_cap_knee k < 1 the cap is the C2 soft cap terms::soft_cap from k times it. The doubly
// periodic box has no free surface and no surface classes (Physics::from_case).
// With widths w_s = fs_blend_surface > 0 and w_l = fs_blend_layer > 0 the two switches are
// smooth ramps of the stage's own lambda, centred on the thresholds:
// du_i = a (du*_i - (1 - b)(du*_i . n_i) n_i), a = S((lam - lambda_surface) / w_s + 1/2),
// b = S((lam - lambda_layer) / w_l + 1/2), S the C2 smooth step; a width of 0 keeps that
// switch sharp (a, b from the class). A jump of du between two steps (a particle crossing a
// threshold) is a jump of the continuity equation's grid-scale density source; the stiff density
// diffusion answers it with a transient that an implicit stage resolves only to its stage
// order (docs/numerics.md, "Smooth surface switches").
// With a relaxed shifting velocity (set_shift_state, numerics.shift_relax) the du above is only
// the target, kept in tdux_/tduy_; the terms take the given state's du instead.
// The prefactor is the velocity form of Sun et al. (2019) as MODEL.md gives it; the position
// shift of Sun et al. (2017), -CFL Ma (2h)^2 S_i per step, read as a velocity with
// dt = CFL h / c0, would be twice as strong. Public implementations of the 2019 law use 2h U_max
// too (docs/model.md, "Shifting"), and the Taylor-Green check passes with it, so it is kept.
// The bulk of the tensile-instability control (Sun et al. 2018): interior particles none of
// whose neighbours (fluid, or the source of a ghost) is in the free-surface or layer class.
// Their kernel support is complete, so the p_j - p_i form adds no net force beyond the
// lattice disorder; closer to the surface 2 p_i sum grad W V_j is a spurious body force
// (measured: the lab-frame work of the net non-conservative force reached 2.6 dE by
// t/T = 0.5 of the coupled water case at N = 10 with TIC down to lambda = 0.75).
void Rhs::mark_bulk(std::size_t nf) {
  bulk_.assign(nf, 0);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < nf; ++i) {
    if (((class_[i] >> 1) & 3) != 0) continue;
    bool bulk = true;
    const std::uint32_t* nb = nbr_.of(i);
    for (std::uint32_t k = 0; k < nbr_.count(i) && bulk; ++k) {
      const std::uint32_t j = nb[k];
      const std::uint32_t s = j < nf ? j : ghosts_.src[j - nf];
      bulk = ((class_[s] >> 1) & 3) == 0;
    }
    bulk_[i] = bulk ? 1 : 0;
  }
}

void Rhs::pass_shifting(std::size_t nf) {
  if (classify_) mark_bulk(nf);
  if (!phys_.shifting) {
    std::fill(pdux_.begin(), pdux_.end(), 0.0);
    std::fill(pduy_.begin(), pduy_.end(), 0.0);
    return;
  }
  const double pref = -2.0 * phys_.h * phys_.shift_U;
  const double cap = phys_.shift_cap * phys_.shift_U;
  const bool relaxed = ext_dux_ != nullptr;  // delta u is the given state; this is its target
  if (relaxed) {
    tdux_.resize(nf);
    tduy_.resize(nf);
  }
  const double knee = std::min(phys_.shift_cap_knee, 1.0) * cap;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < nf; ++i) {
    const double lam = plam_[i];
    double dux = pref * pdux_[i], duy = pref * pduy_[i];  // the raw sum of pass 1
    // whole factor a (0 on the surface) and share b of the normal part (0 in the layer)
    const int fs = (class_[i] >> 1) & 3;
    const double ws = phys_.fs_blend_surface, wl = phys_.fs_blend_layer;
    const double a = ws > 0.0 ? terms::smooth_step((lam - phys_.lambda_surface) / ws + 0.5)
                              : (fs == 2 ? 0.0 : 1.0);
    const double b = wl > 0.0 ? terms::smooth_step((lam - phys_.lambda_layer) / wl + 0.5)
                              : (fs == 0 ? 1.0 : 0.0);
    if (a == 0.0) {
      dux = duy = 0.0;
    } else if (b < 1.0) {
      double gx = 0, gy = 0;
      const double xi = px_[i], yi = py_[i];
      const std::uint32_t* nb = nbr_.of(i);
      const std::uint32_t cnt = nbr_.count(i);
      for (std::uint32_t k = 0; k < cnt; ++k) {
        const std::uint32_t j = nb[k];
        const double rx = xi - px_[j], ry = yi - py_[j];
        const double r = std::sqrt(rx * rx + ry * ry);
        const double s = (plam_[j] - lam) * kernel_.F(r) * pV_[j];
        gx += s * rx;
        gy += s * ry;
      }
      const double Lxx = L_[3 * i], Lxy = L_[3 * i + 1], Lyy = L_[3 * i + 2];
      const double nx = Lxx * gx + Lxy * gy, ny = Lxy * gx + Lyy * gy;
      const double nn = std::sqrt(nx * nx + ny * ny);
      if (nn > 0.0) {
        const double ex = nx / nn, ey = ny / nn;
        const double dn = (1.0 - b) * (dux * ex + duy * ey);
        dux -= dn * ex;
        duy -= dn * ey;
      } else {
        dux = duy = 0.0;
      }
    }
    if (a < 1.0) {  // only on the surface ramp: the sharp classes keep their bits
      dux *= a;
      duy *= a;
    }
    const double mag = std::sqrt(dux * dux + duy * duy);
    if (mag > knee) {  // the hard cap (knee == cap) or the soft cap's bend
      const double s = terms::soft_cap(mag, cap, phys_.shift_cap_knee) / mag;
      dux *= s;
      duy *= s;
    }
    if (relaxed) {
      tdux_[i] = dux;
      tduy_[i] = duy;
      pdux_[i] = ext_dux_[i];
      pduy_[i] = ext_duy_[i];
    } else {
      pdux_[i] = dux;
      pduy_[i] = duy;
    }
  }
  copy_to_ghosts(nf, true);
}

// The stage totals are summed block by block: each block of kSumBlock consecutive particles
// keeps a Neumaier sum per total in particle order, and the block sums are added in block
// order. Blocks are fixed by the particle order alone, so the totals do not depend on the
// thread count, and no per-particle array is needed for them (13 doubles per particle less).
namespace {
constexpr std::size_t kSumBlock = 64;
// the per-pair sums of pass_main (sfx, sfy: sum grad W V_j; the tensile control is 2 p_i times it)
enum MainSum : int {
  dc_s, ds_s, dd_s, rate_s, apx, apy, asx, asy, avx, avy, atx, aty, sfx, sfy,
  ahx, ahy, ds1_s, dd1_s, ayw, pcw, nacc
};
enum Total : std::size_t {
  kPV, kPVt, kPd, kPs, kPtic, kPpc, kPpcw, kFy, kMv, kPh1, kPd1, kPs1, kFy1, kTotals
};
}  // namespace

inline __attribute__((always_inline)) bool Rhs::pair_geometry(double xi, double yi,
                                                               std::uint32_t j,
                                                               terms::Pair& q) const {
  q.rx = xi - px_[j];
  q.ry = yi - py_[j];
  q.r2 = q.rx * q.rx + q.ry * q.ry;
  if (q.r2 <= coincident_r2()) return false;  // coincident: grad W = 0
  q.inv_r2 = 1.0 / q.r2;
  q.F = kernel_.F(std::sqrt(q.r2));
  q.fx = q.F * q.rx;
  q.fy = q.F * q.ry;
  q.Vj = pV_[j];
  return true;
}

StageTotals Rhs::pass_main(const double* m, std::size_t nf, Derivatives& d,
                           bool implicit_stage) {
  // a1, drho1: the hydrostatic correction per unit phi; gx_, gy_: <grad rho> for output
  for (auto* a : {&a1x_, &a1y_, &drho1_, &gx_, &gy_}) a->resize(nf);
  d.resize(nf);
  if (!delta_in_rho_) d.rho_delta.resize(nf);
  const std::size_t nblocks = (nf + kSumBlock - 1) / kSumBlock;
  block_sums_.assign(nblocks * kTotals, 0.0);
  const double rho0 = phys_.rho0, mu = phys_.mu, g = phys_.g;
  const double K = 8.0;  // 2 (n + 2), n = 2
  const double Cs2 = std::pow(phys_.C_S * phys_.l, 2);
  const bool visc = phys_.viscosity, turb = phys_.turbulence, diff = phys_.diffusion;
  const bool shift = phys_.shifting;
  const double Cd2 = diff ? std::pow(phys_.C_delta * phys_.l, 2) : 0.0;
  const bool tic = phys_.tensile_control;
  const double inv_c02 = 1.0 / (phys_.c0 * phys_.c0);
  const double mu_lam = visc ? mu : 0.0;
  // the switches as coefficients of the vectorised pair loop
  const double K_mu = K * mu_lam;
  const double K_rho_Cs2 = turb ? K * rho0 * Cs2 : 0.0;
  const double udiv = shift && phys_.u_div_du ? 1.0 : 0.0;
  const double coincident2 = coincident_r2();  // as pair_geometry
  // the shifting's continuity terms in the implicit part (numerics.implicit_shifting); at an
  // implicit stage their power is booked from the rate the stage integrates, not here
  const bool shift_imp = shift_implicit();
  const bool shift_rho_power = !(shift_imp && implicit_stage);
  double max_speed = 0, max_nuT = 0, max_rate = 0;
#pragma omp parallel for schedule(static) reduction(max : max_speed, max_nuT, max_rate)
  for (std::size_t b = 0; b < nblocks; ++b) {
    NeumaierSum sum[kTotals];
    for (std::size_t i = b * kSumBlock; i < std::min(nf, (b + 1) * kSumBlock); ++i) {
      const double xi = px_[i], yi = py_[i], ui = pu_[i], vi = pv_[i], rhoi = prho_[i];
      const double pi = pp_[i], gxi = pgx_[i], gyi = pgy_[i];
      const double gx1i = pgx1_[i], gy1i = pgy1_[i];
      const double duxi = pdux_[i], duyi = pduy_[i];
      const double muTi = turb ? rho0 * Cs2 * pnD_[i] : 0.0;  // eq. 4
      // TIC (Sun et al. 2018): bulk particles in tension use p_j - p_i, i.e. an extra
      // 2 p_i grad W V_j. Not within a kernel radius of the free surface (see mark_bulk), and not
      // in spray, where it would turn the spurious tension an isolated particle carries into
      // kinetic energy (measured: E_tic = -7 dE within 0.2 T at N = 16).
      const bool tic_i = tic && pi < 0.0 && bulk_[i];
      const double nDi = pnD_[i];
      double drho_c = 0, drho_s = 0, drho_d = 0;
      double diff_rate = 0;  // sum delta_ij (-F) V_j: the diagonal of the delta-term operator
      const double pi_rho = pi / rhoi;
      terms::Vec ap, as, av, at, atic, sum_f;
      double ay_wall = 0, pc_wall = 0;
      // hydrostatic wall correction, per unit phi: pressure force, wall force, drho/dt parts
      terms::Vec ah;
      double ay_wall1 = 0, drho_s1 = 0, drho_d1 = 0;
      // the pairs k0 <= k < k1 of i; the wall terms only where j is a ghost (the neighbour list
      // holds the fluid neighbours first, then the ghosts). One vectorised loop (omp simd: each
      // sum runs lane by lane in an order fixed by the list alone). Every term carries grad W,
      // so a coincident point (F = 0 there, as grad W; the padding lanes take i itself) adds
      // exactly zero. Switched-off terms are computed with zero coefficients (their
      // inputs are zero: du = 0 without shifting, dp_g = 0 without the hydrostatic correction).
      const std::uint32_t* nb = nbr_.of(i);
      const std::uint32_t self = static_cast<std::uint32_t>(i);
      // the lambda copies what it uses (no reference captures), so that every load in its loop
      // is a gather from a known base
      const auto pairs = [=, this](std::uint32_t k0, std::uint32_t k1, auto ghost,
                                   double (*__restrict a)[kLanes]) __attribute__((always_inline)) {
        constexpr bool kGhost = decltype(ghost)::value;
        // the arrays as locals of this loop (not captures), so that their loads are gathers
        const double *__restrict x = px_.data(), *__restrict y = py_.data();
        const double *__restrict u = pu_.data(), *__restrict v = pv_.data();
        const double *__restrict rho = prho_.data(), *__restrict p = pp_.data();
        const double *__restrict V = pV_.data(), *__restrict nD = pnD_.data();
        const double *__restrict gx = pgx_.data(), *__restrict gy = pgy_.data();
        const double *__restrict gx1 = pgx1_.data(), *__restrict gy1 = pgy1_.data();
        const double *__restrict dux = pdux_.data(), *__restrict duy = pduy_.data();
        const double* __restrict dp = pdp1_.data();
        const WendlandC2 ker = kernel_;
        // a ghost's velocity for viscosity
        const double* __restrict vxv = kGhost ? puv_.data() : pu_.data();
        const double* __restrict vyv = kGhost ? pvv_.data() : pv_.data();
        lane_loop(nb, k0, k1, self, [=](std::size_t l, std::uint32_t j)
                                        __attribute__((always_inline)) {
          const terms::Pair q = lane_pair(xi, yi, x[j], y[j], V[j], coincident2, ker);
          const double ujx = u[j], ujy = v[j];
          const double duxj = dux[j], duyj = duy[j];
          const double dc = terms::continuity(q, rhoi, ujx - ui, ujy - vi);
          a[dc_s][l] += dc;
          const terms::Vec fp = terms::pressure(q, pi, p[j]);
          a[apx][l] += fp.x;
          a[apy][l] += fp.y;
          a[sfx][l] += q.Vj * q.fx;
          a[sfy][l] += q.Vj * q.fy;
          // ghost pressure correction per unit phi (none for fluid neighbours)
          const double dp1 = kGhost ? dp[j >= nf ? j - nf : 0] : 0.0;  // per ghost
          if constexpr (kGhost) {
            // its pressure force: -(phi dp_g) grad_i W_ig V_g
            const terms::Vec fh = terms::pressure(q, 0.0, dp1);
            a[ahx][l] += fh.x;
            a[ahy][l] += fh.y;
            // the ghost density rho_s + phi dp_g / c0^2 in rho_j du_j (linear in rho_j)
            a[ds1_s][l] += terms::continuity_shift(q, 0.0, dp1 * inv_c02, 0.0, 0.0, duxj, duyj);
          }
          a[ds_s][l] += terms::continuity_shift(q, rhoi, rho[j], duxi, duyi, duxj, duyj);
          const terms::Vec fs =
              terms::momentum_shift(q, rho0, udiv, ui, vi, ujx, ujy, duxi, duyi, duxj, duyj);
          a[asx][l] += fs.x;
          a[asy][l] += fs.y;
          // both LES coefficients are a constant times the harmonic mean of ||D||:
          // hm(c a, c b) = c hm(a, b), so one mean serves eq. 3 and eq. 4
          const double hmD = terms::harmonic_mean(nDi, nD[j]);
          const double dij = Cd2 * hmD;
          a[rate_s][l] -= dij * q.F * q.Vj;
          a[dd_s][l] += terms::density_diffusion(q, dij, rhoi, rho[j], gxi, gyi, gx[j], gy[j]);
          // psi_ji is linear in (rho_j - rho_i) and the gradients: the correction's part, for
          // fluid neighbours too (their correction gradients pgx1_, pgy1_ are not zero near a
          // wall)
          a[dd1_s][l] += terms::density_diffusion(q, dij, 0.0, dp1 * inv_c02, gx1i, gy1i, gx1[j],
                                            gy1[j]);
          // eq. 4 is linear in the viscosity: the pair's pi_ij grad W V_j once, then scaled
          const terms::Vec unit = terms::viscous(q, 1.0, ui - vxv[j], vi - vyv[j]);
          const double fvx = K_mu * unit.x, fvy = K_mu * unit.y;
          a[avx][l] += fvx;
          a[avy][l] += fvy;
          const double K_muT = K_rho_Cs2 * hmD;  // K mu^T_ij
          const double ftx = K_muT * unit.x, fty = K_muT * unit.y;
          a[atx][l] += ftx;
          a[aty][l] += fty;
          if constexpr (kGhost) {  // the wall acts on i
            // TIC is left out: it is a correction 2 p_i sum_j grad W V_j of i's own pressure,
            // whose split between fluid and ghost neighbours is arbitrary (near the floor the
            // two parts are +-260 N/m while their sum is 0.4 N/m; measured at N = 10, t/T = 0.3)
            a[ayw][l] += fp.y + fs.y + fvy + fty;
            a[pcw][l] += ui * fp.x + vi * fp.y + pi_rho * dc;
          }
        });
      };
      // the lanes of every sum, over both parts of the list, then added in lane order
      alignas(64) double a[nacc][kLanes] = {};
      const std::uint32_t nfl = nbr_.fluid_count(i), cnt = nbr_.count(i);
      pairs(0, nfl, std::false_type{}, a);
      pairs(nfl, cnt, std::true_type{}, a);
      double t[nacc] = {};
      for (int q = 0; q < nacc; ++q)
        for (std::size_t l = 0; l < kLanes; ++l) t[q] += a[q][l];
      {
        drho_c += t[dc_s], drho_s += t[ds_s], drho_d += t[dd_s], diff_rate += t[rate_s];
        ap.x += t[apx], ap.y += t[apy], as.x += t[asx], as.y += t[asy];
        av.x += t[avx], av.y += t[avy], at.x += t[atx], at.y += t[aty];
        sum_f.x += t[sfx], sum_f.y += t[sfy];
        ah.x += t[ahx], ah.y += t[ahy], drho_s1 += t[ds1_s], drho_d1 += t[dd1_s];
        ay_wall1 += t[ahy], ay_wall += t[ayw], pc_wall += t[pcw];
      }
      if (tic_i) atic = {2.0 * pi * sum_f.x, 2.0 * pi * sum_f.y};
      const double inv_rho = 1.0 / rhoi;
      const double mi = m[i];
      const double Vi = mi * inv_rho;
      const double ki = mi * pi * inv_rho * inv_rho;  // m p / rho^2 = d(m e)/d rho
      d.rho[i] = delta_in_rho_ ? drho_c + drho_s + drho_d : (shift_imp ? drho_c : drho_c + drho_s);
      if (!delta_in_rho_) d.rho_delta[i] = shift_imp ? drho_d + drho_s : drho_d;
      d.u[i] = (ap.x + atic.x + as.x + av.x + at.x) * inv_rho;
      d.v[i] = (ap.y + atic.y + as.y + av.y + at.y) * inv_rho;
      d.x[i] = ui + duxi;
      d.y[i] = vi + duyi;
      // powers P_x = m u . a^(x) + m p / rho^2 (drho/dt)^(x)  (MODEL.md section 5)
      sum[kPpc].add(Vi * (ui * ap.x + vi * ap.y) + ki * drho_c);
      sum[kPpcw].add(Vi * pc_wall);
      sum[kPd].add(ki * drho_d);                                                // eq. 7
      sum[kPtic].add(Vi * (ui * atic.x + vi * atic.y));
      sum[kPs].add(Vi * (ui * as.x + vi * as.y) + (shift_rho_power ? ki * drho_s : 0.0) +
                   mi * g * duyi);  // P(du)
      sum[kPV].add(Vi * (ui * av.x + vi * av.y));                               // eq. 6
      sum[kPVt].add(Vi * (ui * at.x + vi * at.y));                              // eq. 6
      sum[kFy].add(Vi * ay_wall);
      sum[kMv].add(mi * vi);
      gx_[i] = gxi;
      gy_[i] = gyi;
      a1x_[i] = ah.x * inv_rho;
      a1y_[i] = ah.y * inv_rho;
      drho1_[i] = drho_s1 + drho_d1;
      sum[kPh1].add(Vi * (ui * ah.x + vi * ah.y));
      sum[kPd1].add(ki * drho_d1);
      sum[kPs1].add(ki * drho_s1);
      sum[kFy1].add(Vi * ay_wall1);
      max_speed = std::max(max_speed, std::sqrt(ui * ui + vi * vi));
      max_nuT = std::max(max_nuT, muTi / rho0);
      max_rate = std::max(max_rate, diff_rate);
    }
    for (std::size_t k = 0; k < kTotals; ++k) block_sums_[b * kTotals + k] = sum[k].value();
  }
  NeumaierSum total[kTotals];
  for (std::size_t b = 0; b < nblocks; ++b)
    for (std::size_t k = 0; k < kTotals; ++k) total[k].add(block_sums_[b * kTotals + k]);
  StageTotals t;
  t.P_V = total[kPV].value();
  t.P_V_turb = total[kPVt].value();
  t.P_delta = total[kPd].value();
  t.P_shift = total[kPs].value();
  t.P_tic = total[kPtic].value();
  t.P_pc = total[kPpc].value();
  t.P_pc_wall = total[kPpcw].value();
  t.Fy_wall = total[kFy].value();
  t.mom_y = total[kMv].value();
  t.P_hyd_phi = total[kPh1].value();
  t.P_delta_phi = total[kPd1].value();
  t.P_shift_phi = total[kPs1].value();
  t.Fy_wall_phi = total[kFy1].value();
  t.max_speed = max_speed;
  t.max_nu_T = max_nuT;
  t.max_delta_rate = max_rate;
  return t;
}

StageTotals Rhs::evaluate(const double* x, const double* y, const double* u, const double* v,
                          const double* rho, const double* m, std::size_t nf, Derivatives& d,
                          bool classify) {
  classify_ = classify;
  load_points(x, y, u, v, rho, m, nf);
  return evaluate_passes(m, nf, d, false);
}

StageTotals Rhs::evaluate_passes(const double* m, std::size_t nf, Derivatives& d,
                                 bool implicit_stage) {
  pass_renormalisation(nf);
  pass_shifting(nf);
  StageTotals t = pass_main(m, nf, d, implicit_stage);
  if (diag_momentum_) pass_momentum_diagnostics(nf, t);
  return t;
}

StageTotals Rhs::evaluate_density(const double* rho, const double* m, std::size_t nf,
                                  Derivatives& d) {
  classify_ = false;
  set_densities(rho, m, nf);
  return evaluate_passes(m, nf, d, true);
}

void Rhs::prepare_delta(const double* x, const double* y, const double* u, const double* v,
                        const double* rho, const double* m, std::size_t nf) {
  classify_ = false;
  load_points(x, y, u, v, rho, m, nf);
  pass_renormalisation(nf);
  const bool shift = shift_implicit();
  if (shift) pass_shifting(nf);  // du at this state, frozen in S_0
  const std::size_t n = px_.size();
  rate_.resize(nf);
  op_r_.resize(n);
  op_gx_.resize(n);
  op_gy_.resize(n);
  op_start_.resize(nf + 1);
  op_start_[0] = 0;
  for (std::size_t i = 0; i < nf; ++i) op_start_[i + 1] = op_start_[i] + nbr_.count(i);
  op_w_.resize(op_start_[nf]);
  op_c_.resize(op_start_[nf]);
  op_s_.resize(shift ? op_start_[nf] : 0);
  op_sd_.resize(shift ? nf : 0);
  const double Cd2 = std::pow(phys_.C_delta * phys_.l, 2);
  const double eps2 = coincident_r2();  // coincident points, as pair_geometry
  // the pair coefficients, kLanes pairs at a time (vectorised, as the pair passes): F_ij V_j
  // (pass_renormalisation's gradient), delta_ij (-F_ij) V_j (pass_main's density diffusion)
  // and, with the shifting's terms, the rho_j and rho_i parts of terms::continuity_shift. A
  // coincident pair (and a padding lane, which takes i itself) has r_ij = 0 and gets zero.
  // The two sums (the diffusion's diagonal and S_0's) run in lanes added in lane order.
  const auto coefficients = [&](auto with_shift) {
    constexpr bool kShift = decltype(with_shift)::value;
    const double* __restrict px = px_.data();
    const double* __restrict py = py_.data();
    const double* __restrict pV = pV_.data();
    const double* __restrict pnD = pnD_.data();
    const double* __restrict pdux = pdux_.data();
    const double* __restrict pduy = pduy_.data();
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < nf; ++i) {
      const double xi = px[i], yi = py[i], nDi = pnD[i];
      const double duxi = pdux[i], duyi = pduy[i];
      const std::uint32_t* nb = nbr_.of(i);
      const std::uint32_t self = static_cast<std::uint32_t>(i);
      const std::uint32_t cnt = nbr_.count(i);
      float* __restrict w = op_w_.data() + op_start_[i];
      float* __restrict c = op_c_.data() + op_start_[i];
      float* __restrict sc = kShift ? op_s_.data() + op_start_[i] : nullptr;
      alignas(64) double rate_l[kLanes] = {}, sdiag_l[kLanes] = {};
      alignas(32) float wl[kLanes], cl[kLanes], sl[kLanes];  // one block's coefficients
      lane_loop(
          nb, 0, cnt, self,
          [&](std::size_t l, std::uint32_t j) __attribute__((always_inline)) {
            const terms::Pair q = lane_pair(xi, yi, px[j], py[j], pV[j], eps2, kernel_);
            const double FV = q.F * q.Vj;
            const double ck = -Cd2 * terms::harmonic_mean(nDi, pnD[j]) * FV;
            rate_l[l] += ck;
            wl[l] = static_cast<float>(FV);
            cl[l] = static_cast<float>(ck);
            if constexpr (kShift) {
              sl[l] = static_cast<float>(
                  terms::continuity_shift(q, 0.0, 1.0, duxi, duyi, pdux[j], pduy[j]));
              sdiag_l[l] += terms::continuity_shift(q, 1.0, 0.0, duxi, duyi, pdux[j], pduy[j]);
            }
          },
          [&](std::size_t k, std::size_t m) __attribute__((always_inline)) {
            std::copy(wl, wl + m, w + k);
            std::copy(cl, cl + m, c + k);
            if constexpr (kShift) std::copy(sl, sl + m, sc + k);
          });
      double rate = 0, sdiag = 0;
      for (std::size_t l = 0; l < kLanes; ++l) {
        rate += rate_l[l];
        sdiag += sdiag_l[l];
      }
      if constexpr (kShift) op_sd_[i] = sdiag;
      rate_[i] = rate - sdiag;
    }
  };
  if (shift)
    coefficients(std::true_type{});
  else
    coefficients(std::false_type{});
}

void Rhs::fill_operator_argument(const double* r) {
  const std::size_t nf = rate_.size();
  const auto& g = ghosts_;
  std::copy(r, r + nf, op_r_.begin());
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < g.size(); ++k) op_r_[nf + k] = r[g.src[k]];
}

double Rhs::shift_row(std::size_t i) const {
  const std::uint32_t* nb = nbr_.of(i);
  const float* sc = op_s_.data() + op_start_[i];
  const std::uint32_t cnt = nbr_.count(i);
  double acc = 0;
  for (std::uint32_t k = 0; k < cnt; ++k) acc += static_cast<double>(sc[k]) * op_r_[nb[k]];
  return acc + op_sd_[i] * op_r_[i];
}

void Rhs::apply_shift(const double* r, double* out) {
  const std::size_t nf = rate_.size();
  fill_operator_argument(r);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < nf; ++i) out[i] = shift_row(i);
}

// pass_renormalisation's <grad rho> and pass_main's density diffusion (terms::density_diffusion)
// on the argument r, with the pair coefficients F_ij V_j and delta_ij (-F_ij) V_j of
// prepare_delta kept in single precision (the operator is applied some ten times per stage;
// recomputing the kernel and the harmonic mean of every pair made it 2-3 times dearer).
void Rhs::apply_delta(const double* r, double* out) {
  const std::size_t nf = rate_.size();
  const bool shift = shift_implicit();
  const auto& g = ghosts_;
  fill_operator_argument(r);
  // the gradient pass; with the shifting's terms their row S_0 r is summed in the same loop
  // (the same order as shift_row, so the same bits) and parked in out
  const auto gradient_rows = [&](auto with_shift) {
    constexpr bool kShift = decltype(with_shift)::value;
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < nf; ++i) {
      const double xi = px_[i], yi = py_[i], ri = op_r_[i];
      double Gx = 0, Gy = 0, S = 0;
      const std::uint32_t* nb = nbr_.of(i);
      const float* w = op_w_.data() + op_start_[i];
      const float* sc = kShift ? op_s_.data() + op_start_[i] : nullptr;
      const std::uint32_t cnt = nbr_.count(i);
      for (std::uint32_t k = 0; k < cnt; ++k) {
        const std::uint32_t j = nb[k];
        const double rj = op_r_[j];
        const double s = (rj - ri) * static_cast<double>(w[k]);
        Gx += s * (xi - px_[j]);
        Gy += s * (yi - py_[j]);
        if constexpr (kShift) S += static_cast<double>(sc[k]) * rj;
      }
      const double Lxx = L_[3 * i], Lxy = L_[3 * i + 1], Lyy = L_[3 * i + 2];
      op_gx_[i] = Lxx * Gx + Lxy * Gy;
      op_gy_[i] = Lxy * Gx + Lyy * Gy;
      if constexpr (kShift) out[i] = S + op_sd_[i] * ri;
    }
  };
  if (shift)
    gradient_rows(std::true_type{});
  else
    gradient_rows(std::false_type{});
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < g.size(); ++k) {
    const std::size_t i = nf + k, s = g.src[k];
    op_gx_[i] = g.sx[k] * op_gx_[s];
    op_gy_[i] = g.sy[k] * op_gy_[s];
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < nf; ++i) {
    const double xi = px_[i], yi = py_[i], ri = op_r_[i];
    const double gxi = op_gx_[i], gyi = op_gy_[i];
    double acc = 0;
    const std::uint32_t* nb = nbr_.of(i);
    const float* c = op_c_.data() + op_start_[i];
    const std::uint32_t cnt = nbr_.count(i);
    for (std::uint32_t k = 0; k < cnt; ++k) {
      const std::uint32_t j = nb[k];
      // psi_ji . grad_i W_ij V_j delta_ij = delta_ij (-F) V_j [(r_j - r_i) + 1/2 (g_i + g_j) . r_ij]
      const double bracket =
          (op_r_[j] - ri) + 0.5 * ((gxi + op_gx_[j]) * (xi - px_[j]) + (gyi + op_gy_[j]) * (yi - py_[j]));
      acc += static_cast<double>(c[k]) * bracket;
    }
    out[i] = shift ? acc + out[i] : acc;
  }
}

// The net forces of TIC and of the fluid pairs' u div du (see StageTotals::Fy_tic), with the
// pair formulas of pass_main; serial (a diagnostic). For a tank: in the periodic box the
// image pairs are internal, and this pass leaves their u div du part out.
void Rhs::pass_momentum_diagnostics(std::size_t nf, StageTotals& t) const {
  const bool tic = phys_.tensile_control, udiv = phys_.shifting && phys_.u_div_du;
  NeumaierSum ftic, fud;
  for (std::size_t i = 0; i < nf; ++i) {
    const double pi = pp_[i], duxi = pdux_[i], duyi = pduy_[i];
    const bool tic_i = tic && pi < 0.0 && bulk_[i];
    if (!tic_i && !udiv) continue;
    double aticy = 0, div = 0;
    const std::uint32_t* nb = nbr_.of(i);
    for (std::uint32_t k = 0; k < nbr_.count(i); ++k) {
      const std::uint32_t j = nb[k];
      terms::Pair q;
      if (!pair_geometry(px_[i], py_[i], j, q)) continue;
      if (tic_i) aticy += terms::tensile_control(q, pi).y;
      if (udiv && k < nbr_.fluid_count(i))
        div += terms::shift_divergence(q, duxi, duyi, pdux_[j], pduy_[j]) * q.Vj;
    }
    const double Vi = pV_[i];
    ftic.add(Vi * aticy);
    fud.add(-phys_.rho0 * Vi * pv_[i] * div);
  }
  t.Fy_tic = ftic.value();
  t.Fy_udiv = fud.value();
}

void Rhs::add_body_force(double a_tank, Derivatives& d, StageTotals& t) {
  const double phi = phys_.g + a_tank;  // body force -phi j of the tank frame (MODEL.md section 2)
  phi_ = phi;
  const std::size_t nf = d.v.size();
  if (phys_.wall_hydrostatic) {
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < nf; ++i) {
      d.u[i] += phi * a1x_[i];
      d.v[i] += phi * a1y_[i] - phi;
      d.rho[i] += phi * drho1_[i];
      gx_[i] += phi * pgx1_[i];
      gy_[i] += phi * pgy1_[i];
    }
    t.P_hyd = phi * t.P_hyd_phi;
    t.P_delta += phi * t.P_delta_phi;
    t.P_shift += phi * t.P_shift_phi;
    t.Fy_wall += phi * t.Fy_wall_phi;
  } else {
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < nf; ++i) d.v[i] -= phi;
  }
  t.P_ext = -a_tank * t.mom_y;
}

std::vector<double> Rhs::point_pressure() const {
  std::vector<double> p(pp_.size());
  const std::size_t nf = p.size() - pdp1_.size();
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = pp_[i] + (i < nf ? 0.0 : phi_ * pdp1_[i - nf]);
  return p;
}

std::vector<std::int8_t> Rhs::free_surface_flags(std::size_t nf) const {
  std::vector<std::int8_t> f(nf, 0);
  for (std::size_t i = 0; i < nf && i < class_.size(); ++i)
    f[i] = static_cast<std::int8_t>((class_[i] >> 1) & 3);
  return f;
}

void Rhs::renormalised_gradient(const std::vector<double>& f, std::size_t nf,
                                std::vector<double>& gx, std::vector<double>& gy) const {
  gx.assign(nf, 0.0);
  gy.assign(nf, 0.0);
  for (std::size_t i = 0; i < nf; ++i) {
    double Gx = 0, Gy = 0;
    for (std::uint32_t k = 0; k < nbr_.count(i); ++k) {
      const std::uint32_t j = nbr_.of(i)[k];
      const double rx = px_[i] - px_[j], ry = py_[i] - py_[j];
      const double FV = kernel_.F(std::sqrt(rx * rx + ry * ry)) * pV_[j];
      Gx += (f[j] - f[i]) * FV * rx;
      Gy += (f[j] - f[i]) * FV * ry;
    }
    gx[i] = L_[3 * i] * Gx + L_[3 * i + 1] * Gy;
    gy[i] = L_[3 * i + 1] * Gx + L_[3 * i + 2] * Gy;
  }
}

}  // namespace slosh
