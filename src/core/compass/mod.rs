//! Point compassing (to be written)
