//! Ipopt's `ApplicationReturnStatus` mapped onto the shared [`StatusKind`].

use ipopt_sys::ApplicationReturnStatus as R;
use nlp::StatusKind;

/// What one raw Ipopt return code means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct RawStatus {
    /// The shared kind.
    pub kind: StatusKind,
    /// The enum name exactly as in `IpReturnCodes_inc.h` (`"Solve_Succeeded"`).
    pub name: &'static str,
    /// Ipopt's own console line for it (or a description where it prints none).
    pub line: &'static str,
}

const fn raw(kind: StatusKind, name: &'static str, line: &'static str) -> RawStatus {
    RawStatus { kind, name, line }
}

/// Maps every `ApplicationReturnStatus` of Ipopt 3.11; an unknown code is
/// [`StatusKind::Other`] named `"Unknown_Return_Status"`.
pub(crate) fn raw_status(code: i32) -> RawStatus {
    use StatusKind::*;
    match R(code) {
        R::Solve_Succeeded => raw(Solved, "Solve_Succeeded", "EXIT: Optimal Solution Found."),
        R::Solved_To_Acceptable_Level => {
            raw(Acceptable, "Solved_To_Acceptable_Level", "EXIT: Solved To Acceptable Level.")
        }
        R::Infeasible_Problem_Detected => raw(
            Infeasible,
            "Infeasible_Problem_Detected",
            "EXIT: Converged to a point of local infeasibility. Problem may be infeasible.",
        ),
        R::Search_Direction_Becomes_Too_Small => raw(
            Numerical,
            "Search_Direction_Becomes_Too_Small",
            "EXIT: Search Direction is becoming Too Small.",
        ),
        R::Diverging_Iterates => {
            raw(Diverging, "Diverging_Iterates", "EXIT: Iterates diverging; problem might be unbounded.")
        }
        R::User_Requested_Stop => raw(
            UserStop,
            "User_Requested_Stop",
            "EXIT: Stopping optimization at current point as requested by user.",
        ),
        // Only for square problems (as many equalities as free variables):
        // a feasible point is all there is to find, but it is not an optimum
        // of an objective, so it is not reported as Solved.
        R::Feasible_Point_Found => {
            raw(Other, "Feasible_Point_Found", "EXIT: Feasible point for square problem found.")
        }
        R::Maximum_Iterations_Exceeded => {
            raw(IterationLimit, "Maximum_Iterations_Exceeded", "EXIT: Maximum Number of Iterations Exceeded.")
        }
        R::Restoration_Failed => raw(Numerical, "Restoration_Failed", "EXIT: Restoration Failed!"),
        R::Error_In_Step_Computation => raw(
            Numerical,
            "Error_In_Step_Computation",
            "EXIT: Error in step computation (regularization becomes too large?)!",
        ),
        R::Maximum_CpuTime_Exceeded => {
            raw(TimeLimit, "Maximum_CpuTime_Exceeded", "EXIT: Maximum CPU time exceeded.")
        }
        R::Not_Enough_Degrees_Of_Freedom => {
            raw(Other, "Not_Enough_Degrees_Of_Freedom", "EXIT: Problem has too few degrees of freedom.")
        }
        R::Invalid_Problem_Definition => {
            raw(Other, "Invalid_Problem_Definition", "EXIT: Problem has an invalid definition.")
        }
        R::Invalid_Option => raw(
            Other,
            "Invalid_Option",
            "EXIT: Invalid option encountered (Ipopt accepted it when set but rejected it when solving; \
             raise verbosity to see why).",
        ),
        R::Invalid_Number_Detected => raw(
            EvaluationError,
            "Invalid_Number_Detected",
            "EXIT: Invalid number in NLP function or derivative detected.",
        ),
        R::Unrecoverable_Exception => {
            raw(Other, "Unrecoverable_Exception", "EXIT: Some uncaught Ipopt exception encountered.")
        }
        R::NonIpopt_Exception_Thrown => {
            raw(Other, "NonIpopt_Exception_Thrown", "EXIT: Unknown (non-Ipopt) exception caught in Ipopt.")
        }
        R::Insufficient_Memory => raw(Other, "Insufficient_Memory", "EXIT: Not enough memory."),
        R::Internal_Error => raw(Other, "Internal_Error", "EXIT: INTERNAL ERROR: Unknown SolverReturn value."),
        _ => raw(Other, "Unknown_Return_Status", "Ipopt returned a code this backend does not know."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_of_ipopt_3_11_has_its_enum_name() {
        let codes = [
            (0, "Solve_Succeeded", StatusKind::Solved),
            (1, "Solved_To_Acceptable_Level", StatusKind::Acceptable),
            (2, "Infeasible_Problem_Detected", StatusKind::Infeasible),
            (
                3,
                "Search_Direction_Becomes_Too_Small",
                StatusKind::Numerical,
            ),
            (4, "Diverging_Iterates", StatusKind::Diverging),
            (5, "User_Requested_Stop", StatusKind::UserStop),
            (6, "Feasible_Point_Found", StatusKind::Other),
            (
                -1,
                "Maximum_Iterations_Exceeded",
                StatusKind::IterationLimit,
            ),
            (-2, "Restoration_Failed", StatusKind::Numerical),
            (-3, "Error_In_Step_Computation", StatusKind::Numerical),
            (-4, "Maximum_CpuTime_Exceeded", StatusKind::TimeLimit),
            (-10, "Not_Enough_Degrees_Of_Freedom", StatusKind::Other),
            (-11, "Invalid_Problem_Definition", StatusKind::Other),
            (-12, "Invalid_Option", StatusKind::Other),
            (-13, "Invalid_Number_Detected", StatusKind::EvaluationError),
            (-100, "Unrecoverable_Exception", StatusKind::Other),
            (-101, "NonIpopt_Exception_Thrown", StatusKind::Other),
            (-102, "Insufficient_Memory", StatusKind::Other),
            (-199, "Internal_Error", StatusKind::Other),
        ];
        for (code, name, kind) in codes {
            let s = raw_status(code);
            assert_eq!((s.name, s.kind), (name, kind), "code {code}");
        }
        assert_eq!(raw_status(42).name, "Unknown_Return_Status");
    }
}
