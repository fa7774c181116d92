//! `carrot learn --from LOG`: offline learning from a training set (in progress).
