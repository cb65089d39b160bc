//! placeholder (work in progress).
