//! hydrohil-plot (work in progress).
