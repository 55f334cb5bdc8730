//! The tuner's cost: an expression over a run's metrics, parsed once and evaluated per run.
//!
//! Grammar: numbers (`1000`, `0.05`, `1e-3`), metric names (every result of a run in the metric
//! catalogue, `crate::metrics::run_metrics`, as `sweep.csv` names them: `peak_power_w.wheel_w`), `+ - * /`,
//! parentheses, unary minus, and `max(a, b, ...)`, `min(a, b, ...)`, `abs(a)`. A flag is 0 or
//! 1 (`fell`), a list its length (`replan_times_s`); a metric with no value
//! (`target_reached_s` when the target was never reached, text) is NaN, and a run whose cost
//! is not a finite number costs [`NOT_FINITE_COST`].

use crate::metrics::{self, Metric, MetricSource};

/// The cost of one run when its expression is not a finite number (NaN metrics).
pub const NOT_FINITE_COST: f64 = 1e4;

/// The penalty [`DEFAULT_COST`] adds for a fall or a fault (NaN) of a run.
pub const FALL_PENALTY: f64 = 1000.0;

/// The default cost of one run: a weighted sum (every weight 1) of normalised metrics, each
/// term 1 where the metric is at its scale, plus [`FALL_PENALTY`] for a fall or a fault. The
/// scales are the paper's bounds where it gives one (Section IV-A): the speed error's 2.656 %
/// of 5 m/s = 0.1328 m/s, the height error's 4.84 mm, the pitch error's 0.0184 rad; the
/// chattering's is the default gains' value on `paper_velocity` (383 N m/s, rounded; the
/// paper gives none); the slip speed's 0.05 m/s is the friction envelope's threshold for
/// slip (docs/results.md). A candidate's cost is the sum over every given scenario.
pub const DEFAULT_COST: &str = "speed_error_max_abs_mps / 0.1328 \
+ max(abs(height_error_min_m), abs(height_error_max_m)) / 0.00484 \
+ max(abs(pitch_error_min_rad), abs(pitch_error_max_rad)) / 0.0184 \
+ chatter_torque_tv_nm_per_s / 383 \
+ slip_speed_max_mps / 0.05 \
+ 1000 * fell";

/// A parsed cost expression.
#[derive(Debug, Clone, PartialEq)]
pub struct CostExpr {
    text: String,
    root: Node,
    /// The metrics it reads, indexed by [`Node::Metric`].
    metrics: Vec<Metric>,
}

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Number(f64),
    Metric(usize),
    Neg(Box<Node>),
    Binary(Op, Box<Node>, Box<Node>),
    Call(Func, Vec<Node>),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Add,
    Sub,
    Mul,
    Div,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Func {
    Max,
    Min,
    Abs,
}

/// Why an expression does not parse, with the position (in characters) where it fails.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--cost `{}`: {message}", shown(text))]
pub struct CostError {
    pub text: String,
    pub message: String,
}

/// An expression as an error shows it: whole up to 120 characters, else its first 100 and
/// how many more (a message of 200,000 parentheses helps nobody).
fn shown(text: &str) -> String {
    let n = text.chars().count();
    if n <= 120 {
        text.to_string()
    } else {
        let head: String = text.chars().take(100).collect();
        format!("{head}... ({} characters more)", n - 100)
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Number(f64),
    Name(String),
    Sym(char),
}

fn tokens(text: &str) -> Result<Vec<(usize, Token)>, String> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let start = i;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            while i < chars.len()
                && (chars[i].is_ascii_digit()
                    || chars[i] == '.'
                    || matches!(chars[i], 'e' | 'E')
                    || (matches!(chars[i], '+' | '-') && matches!(chars[i - 1], 'e' | 'E')))
            {
                i += 1;
            }
            let s: String = chars[start..i].iter().collect();
            let v = s
                .parse::<f64>()
                .map_err(|_| format!("`{s}` at {start} is not a number"))?;
            out.push((start, Token::Number(v)));
        } else if c.is_ascii_alphabetic() || c == '_' {
            while i < chars.len()
                && (chars[i].is_ascii_alphanumeric() || chars[i] == '_' || chars[i] == '.')
            {
                i += 1;
            }
            out.push((start, Token::Name(chars[start..i].iter().collect())));
        } else if "+-*/(),".contains(c) {
            out.push((start, Token::Sym(c)));
            i += 1;
        } else {
            return Err(format!("unexpected `{c}` at {start}"));
        }
    }
    Ok(out)
}

/// The most tokens an expression may have: a cost is a line of tens; a bound keeps the
/// parsed tree (evaluated and dropped recursively) shallow enough for any thread's stack.
pub const MAX_TOKENS: usize = 1000;
/// The deepest nesting of parentheses, calls and unary minus (the parser recurses per level;
/// found by `tests/properties.rs`: 100,000 `(` overflowed the stack and aborted the process).
pub const MAX_DEPTH: usize = 64;

/// A recursive-descent parser over the tokens.
struct Parser {
    toks: Vec<(usize, Token)>,
    at: usize,
    metrics: Vec<Metric>,
    end: usize,
    /// The nesting where the parser is (parentheses, calls, unary minus).
    depth: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Token> {
        self.toks.get(self.at).map(|(_, t)| t)
    }
    fn pos(&self) -> usize {
        self.toks.get(self.at).map_or(self.end, |(p, _)| *p)
    }
    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(&Token::Sym(c)) {
            self.at += 1;
            true
        } else {
            false
        }
    }
    fn expect(&mut self, c: char) -> Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!("expected `{c}` at {}", self.pos()))
        }
    }
    /// expr := term (('+' | '-') term)*
    fn expr(&mut self) -> Result<Node, String> {
        let mut left = self.term()?;
        loop {
            let op = if self.eat('+') {
                Op::Add
            } else if self.eat('-') {
                Op::Sub
            } else {
                return Ok(left);
            };
            left = Node::Binary(op, Box::new(left), Box::new(self.term()?));
        }
    }
    /// term := unary (('*' | '/') unary)*
    fn term(&mut self) -> Result<Node, String> {
        let mut left = self.unary()?;
        loop {
            let op = if self.eat('*') {
                Op::Mul
            } else if self.eat('/') {
                Op::Div
            } else {
                return Ok(left);
            };
            left = Node::Binary(op, Box::new(left), Box::new(self.unary()?));
        }
    }
    /// unary := '-' unary | primary; each level counted against [`MAX_DEPTH`].
    fn unary(&mut self) -> Result<Node, String> {
        if self.depth >= MAX_DEPTH {
            return Err(format!(
                "nested deeper than {MAX_DEPTH} levels at {}",
                self.pos()
            ));
        }
        self.depth += 1;
        let node = if self.eat('-') {
            self.unary().map(|n| Node::Neg(Box::new(n)))
        } else {
            self.primary()
        };
        self.depth -= 1;
        node
    }
    /// primary := number | metric | func '(' expr (',' expr)* ')' | '(' expr ')'
    fn primary(&mut self) -> Result<Node, String> {
        let pos = self.pos();
        match self.peek().cloned() {
            Some(Token::Number(v)) => {
                self.at += 1;
                Ok(Node::Number(v))
            }
            Some(Token::Sym('(')) => {
                self.at += 1;
                let e = self.expr()?;
                self.expect(')')?;
                Ok(e)
            }
            Some(Token::Name(name)) => {
                self.at += 1;
                let func = match name.as_str() {
                    "max" => Some(Func::Max),
                    "min" => Some(Func::Min),
                    "abs" => Some(Func::Abs),
                    _ => None,
                };
                if let Some(f) = func {
                    self.expect('(')?;
                    let mut args = vec![self.expr()?];
                    while self.eat(',') {
                        args.push(self.expr()?);
                    }
                    self.expect(')')?;
                    let ok = match f {
                        Func::Abs => args.len() == 1,
                        _ => args.len() >= 2,
                    };
                    if !ok {
                        return Err(format!(
                            "`{name}` at {pos} takes {}, got {}",
                            if f == Func::Abs {
                                "1 argument"
                            } else {
                                "2 or more arguments"
                            },
                            args.len()
                        ));
                    }
                    return Ok(Node::Call(f, args));
                }
                let known = metrics::run_metrics();
                let Some(metric) = metrics::lookup(&name).filter(|k| known.contains(k)) else {
                    let names: Vec<&str> = known.iter().map(|k| k.name()).collect();
                    return Err(format!(
                        "unknown metric `{name}` at {pos}; the metrics are: {}; the \
                         functions: max, min, abs",
                        names.join(", ")
                    ));
                };
                let i = match self.metrics.iter().position(|m| *m == metric) {
                    Some(i) => i,
                    None => {
                        self.metrics.push(metric);
                        self.metrics.len() - 1
                    }
                };
                Ok(Node::Metric(i))
            }
            Some(Token::Sym(c)) => Err(format!("unexpected `{c}` at {pos}")),
            None => Err(format!("unexpected end at {pos}")),
        }
    }
}

impl CostExpr {
    /// Parses `text`; every name must be a function or a result of a run in the metric
    /// catalogue.
    pub fn parse(text: &str) -> Result<Self, CostError> {
        let err = |message: String| CostError {
            text: text.to_string(),
            message,
        };
        let toks = tokens(text).map_err(err)?;
        if toks.len() > MAX_TOKENS {
            return Err(err(format!(
                "{} tokens, more than the {MAX_TOKENS} an expression may have",
                toks.len()
            )));
        }
        let mut p = Parser {
            toks,
            at: 0,
            metrics: Vec::new(),
            end: text.chars().count(),
            depth: 0,
        };
        let root = p.expr().map_err(err)?;
        if p.at < p.toks.len() {
            return Err(err(format!("unexpected text at {}", p.pos())));
        }
        Ok(CostExpr {
            text: text.to_string(),
            root,
            metrics: p.metrics,
        })
    }

    pub fn text(&self) -> &str {
        &self.text
    }

    /// The expression's value for a run's metrics (NaN where a metric has no number).
    pub fn value(&self, m: &impl MetricSource) -> f64 {
        let values: Vec<f64> = self
            .metrics
            .iter()
            .map(|&k| m.metric(k).number().unwrap_or(f64::NAN))
            .collect();
        eval(&self.root, &values)
    }

    /// The run's cost: [`Self::value`], or [`NOT_FINITE_COST`] where that is not finite.
    pub fn cost(&self, m: &impl MetricSource) -> f64 {
        let v = self.value(m);
        if v.is_finite() {
            v
        } else {
            NOT_FINITE_COST
        }
    }
}

fn eval(n: &Node, metrics: &[f64]) -> f64 {
    match n {
        Node::Number(v) => *v,
        Node::Metric(i) => metrics[*i],
        Node::Neg(a) => -eval(a, metrics),
        Node::Binary(op, a, b) => {
            let (a, b) = (eval(a, metrics), eval(b, metrics));
            match op {
                Op::Add => a + b,
                Op::Sub => a - b,
                Op::Mul => a * b,
                Op::Div => a / b,
            }
        }
        Node::Call(f, args) => {
            let v = args.iter().map(|a| eval(a, metrics));
            match f {
                // NaN anywhere stays NaN (f64::max would drop it)
                Func::Max => v.fold(f64::NEG_INFINITY, |a, b| {
                    if a.is_nan() || b.is_nan() {
                        f64::NAN
                    } else {
                        a.max(b)
                    }
                }),
                Func::Min => v.fold(f64::INFINITY, |a, b| {
                    if a.is_nan() || b.is_nan() {
                        f64::NAN
                    } else {
                        a.min(b)
                    }
                }),
                Func::Abs => v.map(f64::abs).sum(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Metrics;
    use crate::scenario::Scenario;

    fn scenario() -> Scenario {
        Scenario::load(
            std::path::Path::new(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/assets/scenarios/paper_velocity.toml"
            )),
            &[],
        )
        .unwrap()
    }

    fn metrics() -> Metrics {
        let mut m = crate::metrics::MetricsBuilder::new(&scenario()).finish(0.0);
        m.speed_error_max_abs_mps = 0.5;
        m.height_error_min_m = -0.003;
        m.height_error_max_m = 0.002;
        m.peak_power_wheel_w = 200.0;
        m.replan_times_s = vec![0.5, 1.0];
        m
    }

    fn value(text: &str) -> f64 {
        CostExpr::parse(text).unwrap().value(&metrics())
    }

    #[test]
    fn arithmetic_follows_precedence_and_reads_metrics() {
        assert_eq!(value("1 + 2 * 3"), 7.0);
        assert_eq!(value("(1 + 2) * 3"), 9.0);
        assert_eq!(value("-2 * -3 - 1"), 5.0);
        assert_eq!(value("8 / 4 / 2"), 1.0);
        assert_eq!(value("1e-3 * 2e3"), 2.0);
        assert_eq!(value("speed_error_max_abs_mps * 4"), 2.0);
        assert_eq!(value("peak_power_w.wheel_w / 100"), 2.0);
        assert_eq!(
            value("max(abs(height_error_min_m), abs(height_error_max_m))"),
            0.003
        );
        assert_eq!(value("min(3, 1, 2)"), 1.0);
        assert_eq!(value("1000 * fell + replan_times_s"), 2.0);
    }

    #[test]
    fn a_metric_with_no_value_costs_the_not_finite_cost() {
        let e = CostExpr::parse("target_reached_s + 1").unwrap();
        assert!(e.value(&metrics()).is_nan());
        assert_eq!(e.cost(&metrics()), NOT_FINITE_COST);
        assert!(value("max(target_reached_s, 1)").is_nan());
    }

    #[test]
    fn the_default_cost_parses_and_a_fall_adds_its_penalty() {
        let e = CostExpr::parse(DEFAULT_COST).unwrap();
        let standing = e.cost(&metrics());
        let mut fell = metrics();
        fell.fell = true;
        assert!((e.cost(&fell) - standing - FALL_PENALTY).abs() < 1e-9);
    }

    #[test]
    fn bad_expressions_are_refused_with_the_reason() {
        let msg = |t: &str| CostExpr::parse(t).unwrap_err().to_string();
        let m = msg("speed_eror + 1");
        assert!(m.contains("unknown metric `speed_eror`"), "{m}");
        assert!(
            m.contains("speed_error_max_abs_mps") && m.contains("fell"),
            "{m}"
        );
        assert!(msg("1 +").contains("unexpected end"));
        assert!(msg("(1 + 2").contains("expected `)`"));
        assert!(msg("1 2").contains("unexpected text at 2"));
        assert!(msg("abs(1, 2)").contains("takes 1 argument"));
        assert!(msg("max(1)").contains("2 or more"));
        assert!(msg("1 $ 2").contains("unexpected `$`"));
        assert!(msg("1.2.3").contains("not a number"));
        // a fact of the machine is no result of the run
        assert!(msg("wall_s").contains("unknown metric `wall_s`"));
    }

    /// Regression (found by `tests/properties.rs`): 100,000 nested parentheses overflowed the
    /// parser's stack and aborted the process; nesting and length are bounded, with errors.
    #[test]
    fn deep_nesting_and_huge_expressions_are_errors_not_stack_overflows() {
        let deep = format!("{}1{}", "(".repeat(400), ")".repeat(400));
        let e = CostExpr::parse(&deep).unwrap_err();
        assert!(e.to_string().contains("nested deeper than 64"), "{e}");
        let minus = format!("{}1", "-".repeat(500));
        assert!(CostExpr::parse(&minus).is_err());
        let e = CostExpr::parse(&vec!["fell"; 100_000].join("+")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("199999 tokens, more than the 1000"), "{msg}");
        assert!(
            msg.len() < 300,
            "the message shows the expression cut: {msg}"
        );
        // 62 parentheses still parse
        let ok = format!("{}1{}", "(".repeat(62), ")".repeat(62));
        let m = crate::metrics::Metrics::default();
        assert_eq!(CostExpr::parse(&ok).unwrap().value(&m), 1.0);
    }
}
