//! hydrohil-model (work in progress).
