//! ctoolc
