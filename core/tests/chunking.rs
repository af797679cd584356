use acego_core::chunking::*;

#[test]
fn horizon_steps_cover_two_seconds() {
    for (hz, h) in [(10.0, 20), (15.0, 30), (20.0, 40), (30.0, 60)] {
        assert_eq!(horizon_steps(hz, 2.0), h, "{hz} Hz");
    }
    assert_eq!(horizon_steps(12.5, 1.0), 13, "12.5 rounds half away from zero");
    assert_eq!(horizon_steps(29.97, 2.0), 60);
}

#[test]
fn phase_and_buckets_at_the_edges() {
    // φ = clip((t + H/2)/L, 0, 1) with H = 60, L = 300.
    assert_eq!(phase(0, 60, 300), 0.1);
    assert_eq!(phase(270, 60, 300), 1.0, "t + H/2 = L exactly");
    assert_eq!(phase(299, 60, 300), 1.0, "clipped at 1");
    assert_eq!(phase(0, 0, 0), 0.0, "empty episode");
    assert_eq!(phase_bucket(0.0, 10), 0);
    assert_eq!(phase_bucket(0.0999, 10), 0);
    assert_eq!(phase_bucket(0.1, 10), 1);
    assert_eq!(phase_bucket(0.95, 10), 9);
    assert_eq!(phase_bucket(1.0, 10), 9, "φ = 1 stays in the last bucket");
    assert_eq!(horizon_bucket(40, 10), 4);
    assert_eq!(horizon_bucket(39, 10), 3);
    assert_eq!(horizon_bucket(60, 10), 6);
    let key = ChunkingParams::default().batch_key(3, 120, 40, 200);
    assert_eq!(key, BatchKey { task_cluster: 3, phase_bucket: 7, horizon_bucket: 4 });
}

#[test]
fn padding_overhead_of_grouped_and_naive_batches() {
    // One batch [40, 60]: pad 20 over 100 steps.
    assert_eq!(padding_overhead([&[40usize, 60][..]]), 0.2);
    assert_eq!(padding_overhead(std::iter::empty::<&[usize]>()), 0.0);
    let k = |h: usize| BatchKey { task_cluster: 0, phase_bucket: 0, horizon_bucket: h / 10 };
    let samples: Vec<(BatchKey, usize)> = [40, 60, 40, 60].into_iter().map(|h| (k(h), h)).collect();
    let (naive, grouped) = padding_overhead_naive_vs_grouped(&samples, 2);
    assert_eq!(naive, 40.0 / 200.0);
    assert_eq!(grouped, 0.0);
}

#[test]
fn phase_bucket_counts_equal_the_step_by_step_buckets() {
    for (h, l, b) in
        [(60, 300, 10), (40, 7, 10), (0, 1, 1), (60, 59, 10), (13, 1000, 7), (200, 10, 3), (1, 0, 4)]
    {
        let mut want = vec![0usize; b];
        for t in 0..l {
            want[phase_bucket_at(t, h, l, b)] += 1;
        }
        assert_eq!(phase_bucket_counts(h, l, b).collect::<Vec<_>>(), want, "H = {h}, L = {l}, B = {b}");
        for t in 0..l {
            let float = phase_bucket(phase(t, h, l), b);
            assert_eq!(phase_bucket_at(t, h, l, b), float, "integer and float buckets agree at t = {t}");
        }
    }
}

/// `step_at_phase` inverts `phase`: for every φ it picks the step whose φ is nearest (brute
/// force over the episode), and every unclipped step maps back to itself.
#[test]
fn step_at_phase_is_the_nearest_step() {
    use acego_core::chunking::{phase, step_at_phase};
    for (len, h) in [(1usize, 0usize), (7, 0), (50, 10), (97, 31), (300, 60)] {
        for k in 0..=200 {
            let target = f64::from(k) / 200.0;
            let t = step_at_phase(target, h, len);
            let best = (0..len).map(|s| (phase(s, h, len) - target).abs()).fold(f64::INFINITY, f64::min);
            assert!(
                (phase(t, h, len) - target).abs() <= best + 1e-12,
                "len {len} H {h} φ {target}: step {t}"
            );
        }
        for s in (0..len).filter(|s| (*s as f64 + h as f64 / 2.0) < len as f64) {
            assert_eq!(step_at_phase(phase(s, h, len), h, len), s);
        }
    }
    assert_eq!(step_at_phase(f64::NAN, 10, 50), 0);
    assert_eq!(step_at_phase(0.5, 0, 0), 0);
}
