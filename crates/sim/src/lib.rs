//! hydrohil-sim (work in progress).
