//! hydrohil-control (work in progress).
