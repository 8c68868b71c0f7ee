//! The JSON number forms of the reports.

/// A measurement or `null` when there is none (or it is not finite).
pub(crate) fn json_opt(v: Option<f64>) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.4}"),
        _ => "null".to_string(),
    }
}

/// A list of numbers, three decimals.
pub(crate) fn json_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.3}")).collect();
    format!("[{}]", items.join(","))
}
