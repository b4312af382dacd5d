#include "apps/schema.hpp"

namespace vpump {

const Schema& vpump_schema() {
  static const Schema schema = [] {
    Schema s;
    s.add("model.name", "tank2d", "tank2d (open tube in a rigid tank, 2D) or loop3d (closed loop, 3D)")
        .add("domain.cells", "512 128", "cell counts (nx ny [nz]); physical sizes stay fixed, h and ds follow")
        .add("fluid.density", "1", "rho, g/cm^3")
        .add("fluid.viscosity", "0.01", "dynamic viscosity mu, g/(cm s)")
        .add("time.t_end", "50", "simulated time, s")
        .add("time.dt", "auto", "time step, s; auto: the LBM derives it from lbm.mach and lbm.u_ref")
        .add("pump.frequency", "1.05", "drive frequency f, Hz")
        .add("pump.amplitude", "0.5", "drive amplitude a, cm (at most the tube radius)")
        .add("pump.duty", "0.5", "the paper's d, in (0, 1]: fraction of the period that squeezes")
        .add("pump.start", "auto", "start of the pumped section, fraction of the pumpable tube; auto: 0.25 (tank2d), 0 (loop3d)")
        .add("pump.end", "auto", "end of the pumped section, fraction of the pumpable tube; auto: 0.5 (tank2d), 1/3 (loop3d)")
        .add("tank2d.box", "20 5", "box X Y, cm")
        .add("tank2d.tube_center_y", "2.5", "y of the tube axis, cm")
        .add("tank2d.tube_radius", "0.5", "tube half-width r, cm")
        .add("tank2d.tube_start", "auto", "x of the tube's left end, cm; auto: X/3")
        .add("tank2d.tube_end", "auto", "x of the tube's right end, cm; auto: 2X/3")
        .add("tank2d.tank_inset", "0.5078125",
             "inset of the rigid tank from the box, cm: one value for every side (13h at 512x128), or two: from "
             "the left and right, from the bottom and top")
        .add("tank2d.spacing_per_h", "0.25", "largest Lagrangian spacing, in meshwidths")
        .add("tank2d.tube_tether", "900", "tether stiffness c_t on every tube point")
        .add("tank2d.tank_tether", "26000", "tether stiffness c_t on the tank")
        .add("tank2d.stretch", "120", "stretching stiffness c_s on the tube lines and the tank")
        .add("loop3d.box", "4 16 8", "box X Y Z, cm; the loop lies in x = X/2, its tubes at z = Z/4 and 3Z/4")
        .add("loop3d.tube_radius", "0.8", "tube radius R, cm")
        .add("loop3d.spacing_per_h", "0.5", "largest Lagrangian spacing in both directions, in meshwidths")
        .add("loop3d.soft_tether", "10", "tether stiffness c_t on the soft tube")
        .add("loop3d.rigid_tether", "1000", "tether stiffness c_t on the rigid tube and the tori")
        .add("loop3d.stretch", "100", "stretching stiffness c_s on both fiber families")
        .add("loop3d.bend", "0.2", "bending coefficient c_b on both fiber families")
        .add("ib.kernel", "cosine4", "delta kernel: cosine4, peskin4, roma3 or linear2")
        .add("lbm.collision", "regularized", "bgk, trt or regularized (default: the only one stable on every tank2d case)")
        .add("lbm.mach", "0.08", "target Mach number at lbm.u_ref; sets dt when time.dt = auto")
        .add("lbm.scaling", "acoustic",
             "how time.dt = auto follows the grid: acoustic (lbm.mach on every grid, dt ~ h) or diffusive (the tau of "
             "lbm.mach on the reference grid on every grid, dt ~ h^2, Ma ~ h: the incompressible limit as h -> 0)")
        .add("lbm.reference_nx", "auto",
             "cells along x of diffusive scaling's reference grid; auto: the default grid's (512 tank2d, 32 loop3d)")
        .add("lbm.u_ref", "30", "reference speed for the Mach target, cm/s (measured peak ~27 cm/s at 2.15 Hz)")
        .add("lbm.precision", "double",
             "storage of the populations: double, or single (f - w in float, half the memory; arithmetic stays double)")
        .add("lbm.trt_magic", "0.1875", "TRT magic parameter Lambda = (tau+ - 1/2)(tau- - 1/2)")
        .add("lbm.mach_limit", "0.2", "a run whose max Mach number exceeds this stops with exit 3")
        .add("spectral.coupling", "staggered",
             "where the IB meets the MAC grid: staggered (each velocity component at its own faces, Peskin's) or "
             "collocated (every component at the nodes, as the LBM's; shifted to and from the faces by half a cell, "
             "spectrally: a diagnostic of the LBM-spectral difference)")
        .add("spectral.cfl_limit", "1", "a spectral run whose max CFL number u dt / h exceeds this stops with exit 3")
        .add("diagnostics.flux_x", "auto", "x (cm) of the flux section (tank2d); auto: the tube's right end")
        .add("diagnostics.sample_interval", "0.001", "s between samples written to series.h5")
        .add("diagnostics.sections", "500", "evenly spaced tube sections for the space-averaged loops (tank2d), besides the paper's five")
        .add("diagnostics.loop_periods", "5", "last whole periods phase-averaged into each section's flow-pressure loop")
        .add("diagnostics.loop_bins", "100", "phase bins per loop (at most the samples per period)")
        .add("diagnostics.check_interval", "10", "steps between the guards on Mach number and finiteness")
        .add("output.dir", "runs/tank2d", "the run folder (overridden by --out)")
        .add("output.field_interval", "0", "s between VTK field dumps; 0 means none")
        .add("output.checkpoint_interval", "0",
             "s between checkpoints (RUN/checkpoint.h5, replaced atomically); 0: none, but SIGINT/SIGTERM still write one");
    return s;
  }();
  return schema;
}

}  // namespace vpump
