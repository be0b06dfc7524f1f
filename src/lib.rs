//! forcectl
