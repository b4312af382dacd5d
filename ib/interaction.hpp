#pragma once
// The IB interaction (docs/model.md): the markers' stencils, spreading and
// interpolation, one concept per header:
//   ib/stencils.hpp     the nodes and weights of delta_h(x - X_k), and the colouring
//   ib/spread.hpp       f(x) += sum_k F_k delta_h(x - X_k) dA_k
//   ib/interpolate.hpp  U_k   = sum_x u(x) delta_h(x - X_k) h^D
// Spreading and interpolation with the same stencils are exact adjoints,
// <S F, u> h^D = <F, J u>_dA, and spreading conserves the total force. Both
// are deterministic whatever the thread count.
#include "ib/interpolate.hpp"
#include "ib/spread.hpp"
#include "ib/stencils.hpp"
