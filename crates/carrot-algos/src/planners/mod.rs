//! Planners: (in progress)
