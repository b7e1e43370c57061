//! Image files in and out (placeholder until the io work lands).
