//! Placing point labels so that they do not overlap: a greedy search over a few positions around
//! each point, in the order the points are given (the most important first).

/// A label's box in backend pixels: left, top, width, height.
pub type Rect = (i32, i32, i32, i32);

fn overlaps(a: Rect, b: Rect) -> bool {
    a.0 < b.0 + b.2 && b.0 < a.0 + a.2 && a.1 < b.1 + b.3 && b.1 < a.1 + a.3
}

fn inside(a: Rect, area: Rect) -> bool {
    a.0 >= area.0 && a.1 >= area.1 && a.0 + a.2 <= area.0 + area.2 && a.1 + a.3 <= area.1 + area.3
}

/// Offsets (from the anchor to the label's top-left corner) for labels of `size` (width, height)
/// at `anchors`, all in backend pixels: for each label in turn the first of the candidate
/// positions — right above, right below, left above, left below, then the same further out — that
/// stays inside `area` and clear of the labels placed before it and of every anchor's `keep_clear`
/// square. A label with no free position takes the first candidate.
pub fn place(
    anchors: &[(i32, i32)],
    sizes: &[(i32, i32)],
    gap: i32,
    keep_clear: i32,
    area: Rect,
) -> Vec<(i32, i32)> {
    let marks: Vec<Rect> = anchors
        .iter()
        .map(|&(x, y)| {
            (
                x - keep_clear,
                y - keep_clear,
                2 * keep_clear,
                2 * keep_clear,
            )
        })
        .collect();
    let mut placed: Vec<Rect> = Vec::new();
    let mut out = Vec::with_capacity(anchors.len());
    for (&(x, y), &(w, h)) in anchors.iter().zip(sizes) {
        let mut candidates = Vec::new();
        for ring in 0..4 {
            let dy = ring * h;
            candidates.extend([
                (gap, -gap - h - dy),
                (gap, gap + dy),
                (-gap - w, -gap - h - dy),
                (-gap - w, gap + dy),
            ]);
        }
        let free = |&(dx, dy): &(i32, i32)| {
            let r = (x + dx, y + dy, w, h);
            inside(r, area)
                && !placed.iter().any(|p| overlaps(*p, r))
                && !marks.iter().any(|m| overlaps(*m, r))
        };
        let chosen = candidates
            .iter()
            .copied()
            .find(free)
            .unwrap_or(candidates[0]);
        placed.push((x + chosen.0, y + chosen.1, w, h));
        out.push(chosen);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crowded_labels_do_not_overlap() {
        // Five points close together, labels 100 × 12.
        let anchors: Vec<(i32, i32)> = (0..5).map(|k| (500 + 10 * k, 300 + 3 * k)).collect();
        let sizes = vec![(100, 12); 5];
        let off = place(&anchors, &sizes, 6, 8, (0, 0, 1000, 600));
        let rects: Vec<Rect> = anchors
            .iter()
            .zip(&off)
            .zip(&sizes)
            .map(|((a, o), s)| (a.0 + o.0, a.1 + o.1, s.0, s.1))
            .collect();
        for i in 0..rects.len() {
            for j in 0..i {
                assert!(!overlaps(rects[i], rects[j]), "{i} and {j}: {rects:?}");
            }
        }
    }
}
