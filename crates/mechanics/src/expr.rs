//! Numbers in model files: a TOML number, or a short arithmetic expression in
//! a string so that angles read as they are written in the thesis
//! (`"3*pi/4"`, `"34 deg"`, `"-90deg"`, `"400e3 * 4.5e-4"`).
//!
//! Grammar: `sum := product (('+'|'-') product)*`,
//! `product := unary (('*'|'/') unary)*`, `unary := '-' unary | atom ['deg']`,
//! `atom := number | 'pi' | '(' sum ')'`. `deg` multiplies by π/180.

/// Evaluates an expression; the error says what was expected where.
pub fn eval(text: &str) -> Result<f64, String> {
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
        depth: 0,
    };
    let v = p.sum()?;
    p.skip_ws();
    if p.i != p.s.len() {
        return Err(format!(
            "unexpected '{}' at character {} of \"{text}\"",
            &text[p.i..],
            p.i + 1
        ));
    }
    if !v.is_finite() {
        return Err(format!("\"{text}\" is not a finite number"));
    }
    Ok(v)
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
    /// Signs and parentheses open: bounded, so that no text can exhaust the stack.
    depth: usize,
}

/// The deepest nesting of signs and parentheses an expression may have.
const MAX_DEPTH: usize = 64;

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }
    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.s.get(self.i).copied()
    }
    fn keyword(&mut self, word: &str) -> bool {
        self.skip_ws();
        if self.s[self.i..].starts_with(word.as_bytes()) {
            self.i += word.len();
            true
        } else {
            false
        }
    }
    fn sum(&mut self) -> Result<f64, String> {
        let mut v = self.product()?;
        while let Some(op @ (b'+' | b'-')) = self.peek() {
            self.i += 1;
            let r = self.product()?;
            v = if op == b'+' { v + r } else { v - r };
        }
        Ok(v)
    }
    fn product(&mut self) -> Result<f64, String> {
        let mut v = self.unary()?;
        while let Some(op @ (b'*' | b'/')) = self.peek() {
            self.i += 1;
            let r = self.unary()?;
            v = if op == b'*' { v * r } else { v / r };
        }
        Ok(v)
    }
    fn nested<T>(
        &mut self,
        inner: impl FnOnce(&mut Self) -> Result<T, String>,
    ) -> Result<T, String> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(format!(
                "more than {MAX_DEPTH} nested signs or parentheses at character {}",
                self.i + 1
            ));
        }
        let v = inner(self);
        self.depth -= 1;
        v
    }
    fn unary(&mut self) -> Result<f64, String> {
        if self.peek() == Some(b'-') {
            self.i += 1;
            return Ok(-self.nested(Self::unary)?);
        }
        let v = self.atom()?;
        Ok(if self.keyword("deg") {
            v.to_radians()
        } else {
            v
        })
    }
    fn atom(&mut self) -> Result<f64, String> {
        match self.peek() {
            Some(b'(') => {
                self.i += 1;
                let v = self.nested(Self::sum)?;
                if self.peek() != Some(b')') {
                    return Err(format!("expected ')' at character {}", self.i + 1));
                }
                self.i += 1;
                Ok(v)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => {
                let start = self.i;
                while self.i < self.s.len() {
                    let c = self.s[self.i];
                    let exp_sign =
                        (c == b'+' || c == b'-') && matches!(self.s[self.i - 1], b'e' | b'E');
                    if c.is_ascii_digit() || c == b'.' || c == b'e' || c == b'E' || exp_sign {
                        self.i += 1;
                    } else {
                        break;
                    }
                }
                let t = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
                t.parse::<f64>()
                    .map_err(|_| format!("\"{t}\" is not a number"))
            }
            _ if self.keyword("pi") => Ok(std::f64::consts::PI),
            _ => Err(format!(
                "expected a number, 'pi' or '(' at character {}",
                self.i + 1
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::eval;
    use std::f64::consts::PI;

    #[test]
    fn expressions_evaluate() {
        assert_eq!(eval("3*pi/4").unwrap(), 3.0 * PI / 4.0);
        assert_eq!(eval("34 deg").unwrap(), 34f64.to_radians());
        assert_eq!(eval("-90deg").unwrap(), -PI / 2.0);
        assert_eq!(eval("400e3 * 4.5e-4").unwrap(), 400e3 * 4.5e-4);
        assert_eq!(eval("1.5e-3+2").unwrap(), 2.0015);
        assert_eq!(eval("-(1 - 3) * 2").unwrap(), 4.0);
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
        assert!(eval(&deep).unwrap_err().contains("nested"));
        assert!(eval(&"-".repeat(100_000)).unwrap_err().contains("nested"));
        let fine = format!("{}1{}", "(".repeat(60), ")".repeat(60));
        assert_eq!(eval(&fine), Ok(1.0));
    }

    #[test]
    fn bad_expressions_say_where() {
        assert!(eval("3*").unwrap_err().contains("expected a number"));
        assert!(eval("pie").unwrap_err().contains("unexpected"));
        assert!(eval("1/0").is_err());
    }
}
