//! The FMU's variables: the value references, descriptors and dispatch generated into
//! touchdown-sim from the one variable table, and the modelDescription.xml generated from the same
//! table by this crate's build script.
pub use touchdown_sim::vars::*;

/// The generated modelDescription.xml (FMI 2.0 Co-Simulation).
pub const MODEL_DESCRIPTION_XML: &str = include_str!(concat!(env!("OUT_DIR"), "/modelDescription.xml"));

/// The documentation's variable table (HTML fragment), generated from the same table.
pub const VARIABLES_HTML: &str = include_str!(concat!(env!("OUT_DIR"), "/variables.html"));

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_xml_and_the_dispatch_come_from_the_same_table() {
        assert_eq!(include_str!(concat!(env!("OUT_DIR"), "/guid.txt")), GUID);
    }

    #[test]
    fn model_description_is_consistent() {
        let xml = MODEL_DESCRIPTION_XML;
        assert!(xml.contains(&format!("guid=\"{GUID}\"")));
        assert!(xml.contains("modelIdentifier=\"touchdown\""));
        assert!(xml.contains("variableNamingConvention=\"structured\""));
        for flag in ["canHandleVariableCommunicationStepSize", "canGetAndSetFMUstate", "canSerializeFMUstate", "canNotUseMemoryManagementFunctions"] {
            assert!(xml.contains(&format!("{flag}=\"true\"")), "{flag}");
        }
        assert_eq!(xml.matches("<ScalarVariable").count(), VARIABLES.len());
        let n_out = VARIABLES.iter().filter(|v| v.causality == Causality::Output).count();
        // each output once in <Outputs> and once in <InitialUnknowns>
        assert_eq!(xml.matches("<Unknown ").count(), 2 * n_out);
        assert!(GUID.len() == 38 && GUID.starts_with('{'));
    }

    /// The capability flags the FMI layer acts on (touchdown_fmi2 refuses the derivative
    /// functions a model does not provide) are the ones modelDescription.xml declares: both come
    /// from the table's [model].
    #[test]
    fn the_fmi_layer_and_the_xml_declare_the_same_capabilities() {
        use crate::fmi::TouchdownFmu;
        use touchdown_fmi2::FmuModel;
        let xml = MODEL_DESCRIPTION_XML;
        assert!(xml.contains(&format!("canInterpolateInputs=\"{}\"", TouchdownFmu::CAN_INTERPOLATE_INPUTS)));
        assert!(xml.contains(&format!("maxOutputDerivativeOrder=\"{}\"", TouchdownFmu::MAX_OUTPUT_DERIVATIVE_ORDER)));
        assert!(xml.contains(&format!("providesDirectionalDerivative=\"{}\"", TouchdownFmu::PROVIDES_DIRECTIONAL_DERIVATIVE)));
        assert_eq!(TouchdownFmu::CAN_INTERPOLATE_INPUTS, CAN_INTERPOLATE_INPUTS);
        assert_eq!(TouchdownFmu::MAX_OUTPUT_DERIVATIVE_ORDER, MAX_OUTPUT_DERIVATIVE_ORDER);
        assert_eq!(TouchdownFmu::PROVIDES_DIRECTIONAL_DERIVATIVE, PROVIDES_DIRECTIONAL_DERIVATIVE);
    }
}
