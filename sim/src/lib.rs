//! # causeway-sim (placeholder until the simulator lands)
