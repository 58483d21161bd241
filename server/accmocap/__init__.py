"""accmocap: low-cost accelerometer motion capture over a sound card (Tiesel & Loviscach 2006)."""

__version__ = "0.1.0"
