//! [`Names`]: the names of a model's states, actions or percepts, shared.

/// A list of names (of states, actions or percepts) shared by a model, its
/// environments and the tables learned in them: cloning one is a reference
/// count, not a copy of a million strings.
pub type Names = std::sync::Arc<Vec<String>>;
