// Butcher tableaux of the additive (IMEX) Runge-Kutta schemes of the integrator
// (numerics.integrator, simulation.cpp): an explicit tableau (ae) for every term but the
// density diffusion, and a stiffly accurate, L-stable ESDIRK tableau (ai) for the density
// diffusion, with the same weights b and nodes c. Kennedy & Carpenter, "Additive Runge-Kutta
// schemes for convection-diffusion-reaction equations", Appl. Numer. Math. 44 (2003) 139-181:
//   ARK3(2)4L[2]SA: 4 stages, order 3 (their Table 1 of section 8);
//   ARK4(3)6L[2]SA: 6 stages, order 4.
// The first stage of both is explicit (ai[0][0] = 0), the implicit diagonal is constant
// (gamma), and b equals the last row of ai (stiff accuracy). The embedded weights d (order
// 2 and 3) give the local error estimate of the step-size control.
#pragma once

namespace slosh {

struct ArkTableau {
  static constexpr int kMaxStages = 6;
  const char* name;
  int stages;
  int order;
  double ae[kMaxStages][kMaxStages];
  double ai[kMaxStages][kMaxStages];
  double b[kMaxStages];
  double c[kMaxStages];
  int embedded_order;        // order of the embedded weights d
  double d[kMaxStages];      // embedded weights (both tableaux), for the error estimate
};

inline const ArkTableau& ark3_tableau() {
  static const ArkTableau t = {
      "ARK3(2)4L[2]SA",
      4,
      3,
      {{0, 0, 0, 0},
       {1767732205903.0 / 2027836641118.0, 0, 0, 0},
       {5535828885825.0 / 10492691773637.0, 788022342437.0 / 10882634858940.0, 0, 0},
       {6485989280629.0 / 16251701735622.0, -4246266847089.0 / 9704473918619.0,
        10755448449292.0 / 10357097424841.0, 0}},
      {{0, 0, 0, 0},
       {1767732205903.0 / 4055673282236.0, 1767732205903.0 / 4055673282236.0, 0, 0},
       {2746238789719.0 / 10658868560708.0, -640167445237.0 / 6845629431997.0,
        1767732205903.0 / 4055673282236.0, 0},
       {1471266399579.0 / 7840856788654.0, -4482444167858.0 / 7529755066697.0,
        11266239266428.0 / 11593286722821.0, 1767732205903.0 / 4055673282236.0}},
      {1471266399579.0 / 7840856788654.0, -4482444167858.0 / 7529755066697.0,
       11266239266428.0 / 11593286722821.0, 1767732205903.0 / 4055673282236.0},
      {0, 1767732205903.0 / 2027836641118.0, 3.0 / 5.0, 1.0},
      2,
      {2756255671327.0 / 12835298489170.0, -10771552573575.0 / 22201958757719.0,
       9247589265047.0 / 10645013368117.0, 2193209047091.0 / 5459859503100.0}};
  return t;
}

inline const ArkTableau& ark4_tableau() {
  static const ArkTableau t = {
      "ARK4(3)6L[2]SA",
      6,
      4,
      {{0, 0, 0, 0, 0, 0},
       {1.0 / 2.0, 0, 0, 0, 0, 0},
       {13861.0 / 62500.0, 6889.0 / 62500.0, 0, 0, 0, 0},
       {-116923316275.0 / 2393684061468.0, -2731218467317.0 / 15368042101831.0,
        9408046702089.0 / 11113171139209.0, 0, 0, 0},
       {-451086348788.0 / 2902428689909.0, -2682348792572.0 / 7519795681897.0,
        12662868775082.0 / 11960479115383.0, 3355817975965.0 / 11060851509271.0, 0, 0},
       {647845179188.0 / 3216320057751.0, 73281519250.0 / 8382639484533.0,
        552539513391.0 / 3454668386233.0, 3354512671639.0 / 8306763924573.0,
        4040.0 / 17871.0, 0}},
      {{0, 0, 0, 0, 0, 0},
       {1.0 / 4.0, 1.0 / 4.0, 0, 0, 0, 0},
       {8611.0 / 62500.0, -1743.0 / 31250.0, 1.0 / 4.0, 0, 0, 0},
       {5012029.0 / 34652500.0, -654441.0 / 2922500.0, 174375.0 / 388108.0, 1.0 / 4.0, 0, 0},
       {15267082809.0 / 155376265600.0, -71443401.0 / 120774400.0, 730878875.0 / 902184768.0,
        2285395.0 / 8070912.0, 1.0 / 4.0, 0},
       {82889.0 / 524892.0, 0, 15625.0 / 83664.0, 69875.0 / 102672.0, -2260.0 / 8211.0,
        1.0 / 4.0}},
      {82889.0 / 524892.0, 0, 15625.0 / 83664.0, 69875.0 / 102672.0, -2260.0 / 8211.0,
       1.0 / 4.0},
      {0, 1.0 / 2.0, 83.0 / 250.0, 31.0 / 50.0, 17.0 / 20.0, 1.0},
      3,
      {4586570599.0 / 29645900160.0, 0, 178811875.0 / 945068544.0, 814220225.0 / 1159782912.0,
       -3700637.0 / 11593932.0, 61727.0 / 225920.0}};
  return t;
}

}  // namespace slosh
