//! Independent references the FEM is checked against. [`rod`] is a planar geometrically
//! exact rod (extension, shear and bending, large rotations) with its own Newton solver
//! and eigen-solver: statics under gravity and a displacement-controlled tendon, and the
//! linearised modes about any equilibrium. It shares no code with the simulator's FEM,
//! only its configuration types, so an agreement between the two means something.

pub mod rod;
