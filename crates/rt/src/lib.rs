//! hydrohil-rt (work in progress).
