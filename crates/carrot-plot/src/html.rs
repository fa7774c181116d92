//! A self-contained HTML report: one page, inline SVG and CSS, no script
//! and nothing fetched from anywhere.
//!
//! A [`Report`] holds one [`Section`] per submission (a run, a Q-table, a
//! configuration of an experiment). With more than one section the page
//! opens with a summary table, one row per section, linking to it.
//!
//! Every figure is a `<figure class="carrot-figure" data-kind="...">`
//! holding an inline `<svg>`, so that a test (or a reader's tool) can find
//! the policy map and the curves.

use std::fmt::Write;

/// The environment a section is about.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EnvSummary {
    /// Its name or spec.
    pub name: String,
    /// Number of states.
    pub states: usize,
    /// Number of actions.
    pub actions: usize,
    /// Discount γ.
    pub discount: f64,
    /// Time limit, if any.
    pub max_steps: Option<u32>,
    /// The map, one line a row, for grids.
    pub map: Option<String>,
}

/// A figure: inline SVG and its caption.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureSvg {
    /// What it shows, as a `data-kind` (`learning-curve`, `policy-map`, `q-table`, `schedule`, `visits`).
    pub kind: String,
    /// The caption.
    pub caption: String,
    /// The SVG document, as rendered by [`crate::render`].
    pub svg: String,
}

/// One submission's part of the report.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Section {
    /// Its title (a file name, a configuration).
    pub title: String,
    /// The environment.
    pub env: EnvSummary,
    /// Hyperparameters, as name and value.
    pub hyperparameters: Vec<(String, String)>,
    /// Figures, in order.
    pub figures: Vec<FigureSvg>,
    /// Text blocks shown as preformatted text (a policy map in text), as title and text.
    pub texts: Vec<(String, String)>,
    /// The evaluation, as name and value.
    pub evaluation: Vec<(String, String)>,
    /// The grade against the optimum, as name and value; empty when there is no optimum.
    pub grade: Vec<(String, String)>,
    /// The summary row's cells after the title, as column name and value.
    pub summary: Vec<(String, String)>,
}

/// A whole report.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// The page title.
    pub title: String,
    /// A line under the title (how it was made).
    pub subtitle: String,
    /// The sections.
    pub sections: Vec<Section>,
}

const CSS: &str = "
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:0 auto;max-width:1100px;padding:1.5rem;color:#222;background:#fff}
h1{margin-bottom:.2rem}h2{border-bottom:2px solid #ddd;padding-bottom:.2rem;margin-top:2.5rem}
.sub{color:#666;margin-top:0}
table{border-collapse:collapse;margin:.5rem 0 1rem}
th,td{border:1px solid #ccc;padding:.25rem .6rem;text-align:left;vertical-align:top}
th{background:#f3f3f3}
td.num{text-align:right;font-variant-numeric:tabular-nums}
pre{background:#f7f7f7;border:1px solid #e3e3e3;padding:.5rem .8rem;line-height:1.25;overflow-x:auto}
figure.carrot-figure{margin:1rem 0;border:1px solid #e3e3e3;padding:.5rem;display:inline-block;max-width:100%}
figure.carrot-figure svg{max-width:100%;height:auto;display:block}
figcaption{color:#555;font-size:.9rem;margin-top:.3rem}
.grid{display:flex;flex-wrap:wrap;gap:1.5rem}
";

/// `text` with `& < > " '` escaped for HTML.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The anchor of the `i`-th section.
pub fn section_id(i: usize) -> String {
    format!("s{}", i + 1)
}

/// The SVG element of a rendered document (the XML declaration, if any, dropped).
fn inline_svg(svg: &str) -> &str {
    svg.find("<svg").map_or("", |i| &svg[i..])
}

fn is_number(v: &str) -> bool {
    v.trim().parse::<f64>().is_ok()
}

fn pairs(out: &mut String, caption: &str, rows: &[(String, String)]) {
    if rows.is_empty() {
        return;
    }
    let _ = write!(out, "<table class=\"pairs\"><caption hidden>{}</caption>", escape(caption));
    for (k, v) in rows {
        let class = if is_number(v) { " class=\"num\"" } else { "" };
        let _ = write!(out, "<tr><th scope=\"row\">{}</th><td{class}>{}</td></tr>", escape(k), escape(v));
    }
    out.push_str("</table>\n");
}

impl Report {
    /// The page.
    pub fn to_html(&self) -> String {
        let mut out = String::new();
        let _ = write!(
            out,
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
             <link rel=\"icon\" href=\"data:,\"><title>{}</title><style>{CSS}</style></head><body>\n",
            escape(&self.title)
        );
        let _ = writeln!(out, "<h1>{}</h1>", escape(&self.title));
        if !self.subtitle.is_empty() {
            let _ = writeln!(out, "<p class=\"sub\">{}</p>", escape(&self.subtitle));
        }
        if self.sections.len() > 1 {
            self.summary(&mut out);
        }
        for (i, s) in self.sections.iter().enumerate() {
            section(&mut out, &section_id(i), s);
        }
        out.push_str("</body></html>\n");
        out
    }

    fn summary(&self, out: &mut String) {
        let mut columns: Vec<&str> = Vec::new();
        for s in &self.sections {
            for (k, _) in &s.summary {
                if !columns.contains(&k.as_str()) {
                    columns.push(k);
                }
            }
        }
        out.push_str("<section id=\"summary\"><h2>Summary</h2><table class=\"summary\"><thead><tr><th>submission</th>");
        for c in &columns {
            let _ = write!(out, "<th>{}</th>", escape(c));
        }
        out.push_str("</tr></thead><tbody>\n");
        for (i, s) in self.sections.iter().enumerate() {
            let _ = write!(out, "<tr><td><a href=\"#{}\">{}</a></td>", section_id(i), escape(&s.title));
            for c in &columns {
                let v = s.summary.iter().find(|(k, _)| k == c).map_or("", |(_, v)| v.as_str());
                let class = if is_number(v) { " class=\"num\"" } else { "" };
                let _ = write!(out, "<td{class}>{}</td>", escape(v));
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody></table></section>\n");
    }
}

fn section(out: &mut String, id: &str, s: &Section) {
    let _ = writeln!(out, "<section id=\"{id}\" class=\"submission\"><h2>{}</h2>", escape(&s.title));
    out.push_str("<h3>Environment</h3>\n");
    let e = &s.env;
    let mut env = vec![
        ("name".to_string(), e.name.clone()),
        ("states".to_string(), e.states.to_string()),
        ("actions".to_string(), e.actions.to_string()),
        ("discount γ".to_string(), e.discount.to_string()),
    ];
    if let Some(m) = e.max_steps {
        env.push(("time limit (steps)".to_string(), m.to_string()));
    }
    out.push_str("<div class=\"grid\"><div>");
    pairs(out, "environment", &env);
    out.push_str("</div>");
    if let Some(map) = &e.map {
        let _ = write!(out, "<div><pre class=\"map\">{}</pre></div>", escape(map));
    }
    out.push_str("</div>\n");
    if !s.hyperparameters.is_empty() {
        out.push_str("<h3>Hyperparameters</h3>\n");
        pairs(out, "hyperparameters", &s.hyperparameters);
    }
    for f in &s.figures {
        let _ = writeln!(
            out,
            "<figure class=\"carrot-figure\" data-kind=\"{}\">{}<figcaption>{}</figcaption></figure>",
            escape(&f.kind),
            inline_svg(&f.svg),
            escape(&f.caption)
        );
    }
    for (title, text) in &s.texts {
        let _ = writeln!(out, "<h3>{}</h3><pre>{}</pre>", escape(title), escape(text));
    }
    if !s.evaluation.is_empty() {
        out.push_str("<h3>Evaluation</h3>\n");
        pairs(out, "evaluation", &s.evaluation);
    }
    if !s.grade.is_empty() {
        out.push_str("<h3>Grade against the optimum</h3>\n");
        pairs(out, "grade", &s.grade);
    }
    out.push_str("</section>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_summary_rows_link_to_sections() {
        let s = |t: &str| Section {
            title: t.to_string(),
            summary: vec![("grade".into(), "0.5".into())],
            ..Section::default()
        };
        let r = Report { title: "a<b".into(), sections: vec![s("x&y"), s("z")], ..Report::default() };
        let html = r.to_html();
        assert!(html.contains("<title>a&lt;b</title>"));
        assert!(html.contains("<a href=\"#s1\">x&amp;y</a>") && html.contains("<section id=\"s2\""));
        assert!(!html.contains("<script") && !html.contains("http://") && !html.contains("https://"));
    }

    #[test]
    fn a_single_section_has_no_summary() {
        let r = Report { sections: vec![Section::default()], ..Report::default() };
        assert!(!r.to_html().contains("id=\"summary\""));
    }
}
