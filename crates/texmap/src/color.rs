//! sRGB transfer functions (placeholder until the io work lands).
