//! `single_malloc_arena` keeps every thread on glibc's main arena (`malloc_info` lists one
//! heap) although threads that allocate would otherwise each get an arena of their own.
//! No test harness (Cargo.toml): this `main` is the only thread when the limit is set.

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn heaps() -> usize {
    use std::io::Read;
    let path = std::env::temp_dir().join(format!("hydrohil-malloc-info-{}.xml", std::process::id()));
    let cpath = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: a FILE opened for writing, handed to malloc_info, closed once.
    unsafe {
        let f = libc::fopen(cpath.as_ptr(), c"w".as_ptr());
        assert!(!f.is_null(), "fopen {}", path.display());
        assert_eq!(libc::malloc_info(0, f), 0);
        libc::fclose(f);
    }
    let mut xml = String::new();
    std::fs::File::open(&path)
        .unwrap()
        .read_to_string(&mut xml)
        .unwrap();
    std::fs::remove_file(&path).unwrap();
    xml.matches("<heap nr=").count()
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn main() {
    assert!(
        hydrohil_rt::single_malloc_arena(),
        "mallopt(M_ARENA_MAX, 1) refused"
    );
    // Eight threads allocating at the same time, each holding its blocks until all have
    // allocated: without the limit glibc gives each of them an arena (up to 8 per core).
    let barrier = std::sync::Arc::new(std::sync::Barrier::new(8));
    let threads: Vec<_> = (0..8)
        .map(|i| {
            let b = std::sync::Arc::clone(&barrier);
            std::thread::spawn(move || {
                let blocks: Vec<Vec<u8>> = (0..2000).map(|k| vec![i as u8; 64 + k % 512]).collect();
                b.wait();
                blocks.iter().map(|v| v.len()).sum::<usize>()
            })
        })
        .collect();
    let total: usize = threads.into_iter().map(|t| t.join().unwrap()).sum();
    assert!(total > 0);
    let n = heaps();
    assert_eq!(
        n, 1,
        "malloc_info lists {n} heaps (arenas): the limit is not in force"
    );
    println!("malloc_arena: 1 passed, 0 failed (one arena for 9 threads)");
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn main() {
    assert!(!hydrohil_rt::single_malloc_arena());
    println!("malloc_arena: skipped (not glibc)");
}
