//! The REF-200 reference hammer: consistency of the network model and its analysis.

mod ref200;
