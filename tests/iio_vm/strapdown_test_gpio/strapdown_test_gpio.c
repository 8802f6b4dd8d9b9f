// SPDX-License-Identifier: GPL-2.0
/*
 * A GPIO chip for the guest test of the bridge circuit's strap (tests/iio_vm/): 8 lines that
 * hold what is written to them and count their changes of level, exported read-only as module
 * parameters (/sys/module/strapdown_test_gpio/parameters/values and .../toggles). The guest
 * kernel has no gpio-mockup or gpio-sim, so libgpiod needs this to see a real /dev/gpiochipN.
 * Built at test time against the guest kernel's headers (tests/iio_vm/run.sh).
 */
#include <linux/gpio/driver.h>
#include <linux/module.h>

#define STRAPDOWN_TEST_LINES 8

static int values[STRAPDOWN_TEST_LINES];
static int toggles[STRAPDOWN_TEST_LINES];
static bool is_input[STRAPDOWN_TEST_LINES];
module_param_array(values, int, NULL, 0444);
MODULE_PARM_DESC(values, "the level of each line");
module_param_array(toggles, int, NULL, 0444);
MODULE_PARM_DESC(toggles, "changes of level of each line since the module was loaded");

static int test_gpio_get(struct gpio_chip *chip, unsigned int offset)
{
	return values[offset];
}

static void test_gpio_set(struct gpio_chip *chip, unsigned int offset, int value)
{
	value = !!value;
	if (values[offset] != value)
		toggles[offset]++;
	values[offset] = value;
}

static int test_gpio_direction_output(struct gpio_chip *chip, unsigned int offset, int value)
{
	is_input[offset] = false;
	test_gpio_set(chip, offset, value);
	return 0;
}

static int test_gpio_direction_input(struct gpio_chip *chip, unsigned int offset)
{
	is_input[offset] = true;
	return 0;
}

static int test_gpio_get_direction(struct gpio_chip *chip, unsigned int offset)
{
	return is_input[offset] ? GPIO_LINE_DIRECTION_IN : GPIO_LINE_DIRECTION_OUT;
}

static struct gpio_chip test_gpio_chip = {
	.label = "strapdown-test-gpio",
	.owner = THIS_MODULE,
	.base = -1,
	.ngpio = STRAPDOWN_TEST_LINES,
	.get = test_gpio_get,
	.set = test_gpio_set,
	.direction_output = test_gpio_direction_output,
	.direction_input = test_gpio_direction_input,
	.get_direction = test_gpio_get_direction,
	.can_sleep = false,
};

static int __init test_gpio_init(void)
{
	int i;

	for (i = 0; i < STRAPDOWN_TEST_LINES; i++)
		is_input[i] = true;
	return gpiochip_add_data(&test_gpio_chip, NULL);
}

static void __exit test_gpio_exit(void)
{
	gpiochip_remove(&test_gpio_chip);
}

module_init(test_gpio_init);
module_exit(test_gpio_exit);
MODULE_DESCRIPTION("strapdown's test GPIO chip: 8 lines that count their toggles");
MODULE_LICENSE("GPL");
