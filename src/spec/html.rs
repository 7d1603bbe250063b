//! The printable HTML of a specification (`maud` templates, escaped by construction):
//! one self-contained page per mount (inline CSS, no scripts, no external resources; A4,
//! one printed page) and an index page linking them. Numbers are the sheet's rounded
//! values; every table header states its unit.

use super::{fixed, num, Sheet, Spec};
use maud::{html, Markup, PreEscaped, DOCTYPE};

/// The inline style sheet: screen and print (A4 portrait, one sheet per page).
const STYLE: &str = "
body { font-family: 'DejaVu Sans', Arial, Helvetica, sans-serif; font-size: 10pt; color: #111; margin: 1.5em auto; max-width: 190mm; }
h1 { font-size: 15pt; margin: 0 0 0.2em 0; }
h2 { font-size: 11pt; margin: 1.1em 0 0.3em 0; border-bottom: 1px solid #999; }
p.sub { margin: 0 0 0.6em 0; color: #444; }
table { border-collapse: collapse; width: 100%; margin: 0.2em 0; }
th, td { border: 1px solid #bbb; padding: 2px 5px; text-align: right; }
th { background: #eee; font-weight: 600; }
td.l, th.l { text-align: left; }
td.nw { white-space: nowrap; }
.conv { font-size: 8pt; color: #333; }
.conv p { margin: 0.25em 0; }
.na { color: #a00; font-style: italic; }
footer { margin-top: 1em; font-size: 8pt; color: #666; }
@page { size: A4 portrait; margin: 12mm; }
@media print { body { margin: 0; max-width: none; } a { color: #111; text-decoration: none; } section.sheet + section.sheet { page-break-before: always; break-before: page; } body { font-size: 9pt; } .conv { font-size: 7pt; } h2 { margin-top: 0.7em; } }
";

fn page(title: &str, body: Markup) -> String {
    html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                meta name="viewport" content="width=device-width, initial-scale=1";
                title { (title) }
                style { (PreEscaped(STYLE)) }
            }
            body { (body) }
        }
    }
    .into_string()
}

fn footer(spec: &Spec) -> Markup {
    html! {
        footer {
            "mountopt " (env!("CARGO_PKG_VERSION")) " supplier specification of " (spec.subject)
            "; powertrain mass " (num(spec.powertrain_mass_kg)) " kg, gravity "
            (num(spec.gravity_m_s2)) " m/s²."
        }
    }
}

fn conventions(spec: &Spec) -> Markup {
    let c = &spec.conventions;
    html! {
        section.conv {
            h2 { "Conventions" }
            p { b { "Axes. " } (c.axes) }
            p { b { "Orientation. " } (c.orientation) }
            p { b { "Preload. " } (c.preload) }
            p { b { "Tolerances. " } (c.tolerance) }
            p { b { "Dynamic rates. " } (c.dynamic) }
            p { b { "Rounding. " } (c.rounding) }
        }
    }
}

fn geometry(spec: &Spec, s: &Sheet) -> Markup {
    let u = &spec.units;
    html! {
        h2 { "Position and orientation" }
        table {
            tr {
                th.l { "elastic centre" }
                th { "x (" (u.length) ")" } th { "y (" (u.length) ")" } th { "z (" (u.length) ")" }
            }
            tr { td.l { "vehicle axes" } @for x in s.position { td { (fixed(x, spec.position_decimals)) } } }
        }
        table {
            tr {
                th.l { "Euler sequence" }
                th { "a (" (u.angle) ")" } th { "b (" (u.angle) ")" } th { "c (" (u.angle) ")" }
            }
            tr {
                td.l { (s.euler_sequence) ": " (s.euler_definition) }
                @for x in s.euler_angles { td { (fixed(x, spec.angle_decimals)) } }
            }
        }
        table {
            tr { th.l { "local axis" } th { "x" } th { "y" } th { "z" } }
            @for d in &s.directions {
                tr { td.l { (d.axis) " (unit vector, vehicle axes)" } @for x in d.vector { td { (num(x)) } } }
            }
        }
    }
}

fn rates(spec: &Spec, s: &Sheet) -> Markup {
    let u = &spec.units;
    html! {
        h2 { "Static rates and preload at curb" }
        table {
            tr {
                th.l { "direction" }
                th { "static rate (" (u.stiffness) ")" }
                th { "min (" (u.stiffness) ")" }
                th { "max (" (u.stiffness) ")" }
                th { "window (%)" }
                th.l { "tolerance source" }
                th { "preload on mount (N)" }
                th { "static deflection (" (u.length) ")" }
            }
            @for d in &s.directions {
                tr {
                    td.l { (d.axis) }
                    td { (num(d.static_rate)) }
                    @match &d.window {
                        Some(w) => {
                            td { (num(w.min)) }
                            td { (num(w.max)) }
                            td { (num(w.minus_percent)) " / +" (num(w.plus_percent)) }
                            td.l { (w.source) }
                        }
                        None => {
                            td.na colspan="4" { "not specified" }
                        }
                    }
                    td { (num(d.preload_n)) }
                    td { (num(d.deflection)) }
                }
            }
        }
        p { "Preload magnitude " (num(s.preload_magnitude_n)) " N (force on the mount, local axes, positive along +u, +v, +w)." }
    }
}

fn dynamic(spec: &Spec, s: &Sheet) -> Markup {
    let u = &spec.units;
    html! {
        h2 { "Dynamic rates" }
        table {
            tr {
                th.l rowspan="2" { "frequency" }
                th rowspan="2" { "(Hz)" }
                @for d in &s.directions { th colspan="2" { (d.axis) } }
            }
            tr {
                @for _ in &s.directions {
                    th { "|K*| (" (u.stiffness) ")" }
                    th { "loss angle (" (u.angle) ")" }
                }
            }
            @for (j, f) in spec.frequencies.iter().enumerate() {
                tr {
                    td.l { (f.label) }
                    td { (num(f.hz)) }
                    @for d in &s.directions {
                        td { (num(d.dynamic[j].magnitude)) }
                        td { (fixed(d.dynamic[j].loss_angle, spec.angle_decimals)) }
                    }
                }
            }
        }
    }
}

fn sheet_body(spec: &Spec, s: &Sheet) -> Markup {
    html! {
        section.sheet {
            h1 { "Mount " (s.name) }
            p.sub {
                "Part: "
                @match &s.part { Some(p) => b { (p) }, None => span.na { "none named" } }
                " · sheet " (s.index) " of " (spec.mounts.len()) " · problem " (spec.problem)
            }
            @if let Some(n) = &s.note { p.sub { "Note: " (n) } }
            (geometry(spec, s))
            (rates(spec, s))
            (dynamic(spec, s))
            (conventions(spec))
            (footer(spec))
        }
    }
}

/// One mount's printable page.
pub fn sheet(spec: &Spec, s: &Sheet) -> String {
    page(
        &format!("{}: mount {} specification", spec.problem, s.name),
        sheet_body(spec, s),
    )
}

/// The index page: a summary table linking each sheet.
pub fn index(spec: &Spec) -> String {
    let u = &spec.units;
    page(
        &format!("{}: mount specification", spec.problem),
        html! {
            section.sheet {
                h1 { "Mount specification: " (spec.problem) }
                p.sub { "Of " (spec.subject) "; " (spec.mounts.len()) " mounts, one sheet each (CSV and JSON beside this page)." }
                table {
                    tr {
                        th.l { "mount" } th.l { "part" }
                        th { "x (" (u.length) ")" } th { "y (" (u.length) ")" } th { "z (" (u.length) ")" }
                        th { "ku (" (u.stiffness) ")" } th { "kv (" (u.stiffness) ")" } th { "kw (" (u.stiffness) ")" }
                        th { "preload (N)" }
                    }
                    @for s in &spec.mounts {
                        tr {
                            td.l { a href={ (s.file_stem) ".html" } { (s.name) } }
                            td.l.nw { (s.part.clone().unwrap_or_default()) }
                            @for x in s.position { td { (fixed(x, spec.position_decimals)) } }
                            @for d in &s.directions { td { (num(d.static_rate)) } }
                            td { (num(s.preload_magnitude_n)) }
                        }
                    }
                }
                (conventions(spec))
                (footer(spec))
            }
        },
    )
}
