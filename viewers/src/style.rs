//! Colours and badges shared by every view.

use acego_core::action::Arm;
use acego_core::qc::Verdict;
use egui::Color32;

pub fn arm_color(arm: Arm) -> Color32 {
    match arm {
        Arm::Left => Color32::from_rgb(60, 140, 255),
        Arm::Right => Color32::from_rgb(255, 140, 40),
    }
}

pub fn verdict_color(v: Verdict) -> Color32 {
    match v {
        Verdict::Keep => Color32::from_rgb(60, 170, 90),
        Verdict::Reject => Color32::from_rgb(220, 60, 60),
        Verdict::Fixup => Color32::from_rgb(230, 180, 40),
    }
}

/// A perceptual ramp for weights in [0, 1] (dark purple → teal → yellow, viridis-like).
pub fn weight_color(w: f64) -> Color32 {
    const STOPS: [(f64, [u8; 3]); 5] = [
        (0.0, [68, 1, 84]),
        (0.25, [59, 82, 139]),
        (0.5, [33, 145, 140]),
        (0.75, [94, 201, 98]),
        (1.0, [253, 231, 37]),
    ];
    if !w.is_finite() {
        return Color32::from_gray(60);
    }
    let w = w.clamp(0.0, 1.0);
    let i = STOPS.iter().position(|(x, _)| *x >= w).unwrap_or(4).max(1);
    let ((x0, c0), (x1, c1)) = (STOPS[i - 1], STOPS[i]);
    let f = (w - x0) / (x1 - x0);
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    Color32::from_rgb(mix(c0[0], c1[0]), mix(c0[1], c1[1]), mix(c0[2], c1[2]))
}

/// Colour of a rule's markers on the timeline.
pub fn rule_color(rule: acego_core::qc::Rule) -> Color32 {
    use acego_core::qc::Rule;
    match rule {
        Rule::Spike => Color32::from_rgb(255, 80, 200),
        Rule::CompleteFinite => Color32::from_rgb(230, 50, 50),
        Rule::Projection => Color32::from_rgb(255, 210, 0),
        _ => Color32::LIGHT_GRAY,
    }
}
