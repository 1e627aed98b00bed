//! Files for people and for ParaView, written from a run's state or its report.
//!
//! * [`paraview`]: the sphere's deformed mesh as VTK XML unstructured grids (`.vtu`) with,
//!   per element, the Cauchy stress tensor, the von Mises stress and the strain energy
//!   density, and per node the displacement and the velocity; and a `.pvd` collection that
//!   lists every snapshot with its time, so ParaView opens a run as an animation.
//! * [`plots`]: the run at a glance, the centre's height, the path angle and the energy
//!   ratios against time, as an SVG.
//! * [`slice`]: the z = 0 plane as a picture (water, void, the sphere coloured by its strain
//!   energy density; axes in mm, time stamp, scale bar, legend), for PNG snapshots and the
//!   frames of the impact's animated GIF.
//! * [`raster`]: the indexed-colour canvas, text, PNG and GIF writing under [`slice`].
pub mod paraview;
pub mod plots;
pub mod raster;
pub mod slice;
