//! hydrohil-config (work in progress).
