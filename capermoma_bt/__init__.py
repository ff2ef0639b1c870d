"""capermoma_bt: coupled active perception for mobile manipulation, as behaviour trees."""

__version__ = "0.1.0"
