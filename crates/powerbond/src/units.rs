//! Units (placeholder, being written).
